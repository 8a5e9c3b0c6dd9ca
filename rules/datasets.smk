def get_part_source(wildcards):
    """(dependency, entry, method) of one dataset part (pose6daug.plan.jobs.part_source)."""
    return jobs.part_source(config, wildcards.part)


def get_dataset_parts(wildcards):
    """A named dataset's parts, in order; waits for the checkpoint only when it has failure-driven sources."""
    name = wildcards.name
    return jobs.dataset_parts(config, name, hard_pairs() if jobs.is_failure_driven(config, name) else None)


rule dataset_part:
    """One source entry (an episode folder, or a batch manifest standing for the folders it lists) as a small
    LeRobot dataset of its valid episodes, encoded once for every dataset that lists it; sources.json records
    which episodes went in and why the others did not."""
    input:
        source=lambda wc: get_part_source(wc)[0],  # the folder, or the manifest of the batch writing it
    output:
        part=directory("results/dataset_parts/{part}"),
    wildcard_constraints:
        part=jobs.PART_PATTERN,
    params:
        entry=lambda wc: get_part_source(wc)[1],
        method=lambda wc: get_part_source(wc)[2],
    log:
        "results/logs/dataset_part/{part}.log",
    benchmark:
        "results/benchmarks/dataset_part/{part}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    conda:
        "../envs/learn.yaml"
    shell:
        "python -m pose6daug.learn.dataset part --entry {params.entry:q} --method {params.method:q}"
        " --out {output.part:q} > {log:q} 2>&1"


rule dataset:
    """A LeRobot v3.0 dataset assembled from its parts in the planned order (config section datasets) with
    lerobot's aggregate_datasets: encoded video is copied, not re-encoded; sources.json records which episodes
    went in."""
    input:
        parts=get_dataset_parts,
    output:
        dataset=directory("results/datasets/{name}"),
    log:
        "results/logs/dataset/{name}.log",
    benchmark:
        "results/benchmarks/dataset/{name}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    conda:
        "../envs/learn.yaml"
    shell:
        "python -m pose6daug.learn.dataset assemble --name {wildcards.name} --repo-id pose6daug/{wildcards.name}"
        " --out {output.dataset} --parts {input.parts} > {log} 2>&1"
