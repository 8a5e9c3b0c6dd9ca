rule train:
    """A policy trained on one dataset (config section training): from scratch, or continued from its init
    policy (the paper's fine-tuning regime); for ``kind: expert``, the scripted expert's record (no training)."""
    input:
        dataset=get_train_dataset,
        init=get_init,
    output:
        policy=directory("results/policies/{policy}/{tseed}"),
    params:
        dataset=lambda wc, input: ["--dataset", input.dataset[0], "--repo-id", jobs.repo_id(input.dataset[0])] if input.dataset else [],
        kind=lambda wc: "expert" if jobs.is_expert(config, wc.policy) else config["training"]["policy"],
        params=lambda wc: as_json(jobs.train_params(config, wc.policy)),
        init=lambda wc, input: ["--init", input.init[0]] if input.init else [],  # words, each quoted
    log:
        "results/logs/train/{policy}/{tseed}.log",
    benchmark:
        "results/benchmarks/train/{policy}/{tseed}.tsv"
    threads: 1  # the small model gains little from a second thread, and parallel trainings then spin on each other
    priority: 10  # on the path to the base policy's rollouts and the failure-driven pairs
    resources:
        mem_mb=8000,
        runtime=120,
        gpu=0,
    conda:
        "../envs/learn.yaml"
    shell:
        "python -m pose6daug.learn.train {params.dataset:q} --policy {params.kind:q}"
        " --params {params.params:q} --seed {wildcards.tseed} {params.init:q} --threads {threads}"
        " --out {output.policy} > {log} 2>&1"
