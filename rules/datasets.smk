rule dataset:
    """A LeRobot v3.0 dataset written with lerobot's API from the valid episodes of its sources (config section
    datasets); sources.json records which episodes went in."""
    input:
        episodes=lambda wc: get_dataset_sources(wc.name)[0],  # folders, or the manifests of the batches writing them
    output:
        dataset=directory("results/datasets/{name}"),
    params:
        entries=lambda wc: get_dataset_sources(wc.name)[1],
        methods=lambda wc: json.dumps(get_dataset_sources(wc.name)[2], sort_keys=True),
    log:
        "results/logs/dataset/{name}.log",
    benchmark:
        "results/benchmarks/dataset/{name}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.learn.dataset --name {wildcards.name} --repo-id pose6daug/{wildcards.name}"
        " --out {output.dataset} --episodes {params.entries} --methods {params.methods:q} > {log} 2>&1"
