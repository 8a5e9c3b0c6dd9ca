rule train:
    """A policy trained on one dataset (config section training): from scratch, or continued from its init
    policy (the paper's fine-tuning regime)."""
    input:
        dataset=lambda wc: f"results/datasets/{config['training']['policies'][wc.policy]['dataset']}",
        init=get_init,
    output:
        policy=directory("results/policies/{policy}/{tseed}"),
    params:
        repo_id=lambda wc: f"pose6daug/{config['training']['policies'][wc.policy]['dataset']}",
        kind=config["training"]["policy"],
        params=lambda wc: as_json(
            config["training"]["params"] if config["training"]["policy"] == "groot_style" else config["training"]["lerobot_args"]
        ),
        init=lambda wc, input: ["--init", input.init[0]] if input.init else [],  # words, each quoted
    log:
        "results/logs/train/{policy}/{tseed}.log",
    benchmark:
        "results/benchmarks/train/{policy}/{tseed}.tsv"
    threads: 2
    resources:
        mem_mb=8000,
        runtime=120,
        gpu=0,
    conda:
        "../envs/learn.yaml"
    shell:
        "python -m pose6daug.learn.train --dataset {input.dataset} --repo-id {params.repo_id:q} --policy {params.kind:q}"
        " --params {params.params:q} --seed {wildcards.tseed} {params.init:q} --threads {threads}"
        " --out {output.policy} > {log} 2>&1"
