rule train:
    """A policy trained on one dataset (config section training): from scratch, or continued from its init
    policy (the paper's fine-tuning regime); for ``kind: expert``, the scripted expert's record (no training)."""
    input:
        dataset=get_train_dataset,
        init=get_init,
    output:
        policy=directory(paths.POLICY),
    params:
        inputs=lambda wc, input: jobs.train_input_args(input.dataset, input.init),  # words, each quoted
        kind=lambda wc: jobs.train_kind(config, wc.policy),
        params=lambda wc: as_json(jobs.train_params(config, wc.policy)),
    log:
        paths.log("train", "{policy}/{tseed}"),
    benchmark:
        paths.benchmark("train", "{policy}/{tseed}")
    threads: 1  # the small model gains little from a second thread, and parallel trainings then spin on each other
    priority: 10  # on the path to the base policy's rollouts and the failure-driven pairs
    resources:
        mem_mb=8000,
        runtime=120,
        gpu=0,
    conda:
        "../envs/learn.yaml"
    shell:
        "python -m pose6daug.learn.train {params.inputs:q} --policy {params.kind:q}"
        " --params {params.params:q} --seed {wildcards.tseed} --threads {threads}"
        " --out {output.policy} > {log} 2>&1"
