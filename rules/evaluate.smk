rule rollout:
    """Rollouts of one trained policy on one object (policy in the loop, RGB views only, RoboCasa's success rule)."""
    input:
        policy="results/policies/{policy}/{tseed}",
        obj="results/objects/{obj}",
    output:
        table="results/rollouts/{policy}/{tseed}/{obj}/{rseed}.parquet",
    params:
        rollout=lambda wc: as_json(jobs.rollout_params(config)),
    log:
        "results/logs/rollout/{policy}/{tseed}/{obj}/{rseed}.log",
    benchmark:
        "results/benchmarks/rollout/{policy}/{tseed}/{obj}/{rseed}.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=60,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.learn.rollout --policy {input.policy} --object {input.obj} --seed {wildcards.rseed}"
        " --params {params.rollout:q} --out {output.table} > {log} 2>&1"


checkpoint hard_objects:
    """Failure-driven target choice: the base policy's rollouts over the evaluation objects mark the hard ones
    (success <= evaluation.hard_threshold, or never seen in training), each paired with source episodes of its
    category; datasets with hard_* sources augment for these pairs."""
    input:
        lambda wc: expand(
            "results/rollouts/{policy}/{tseed}/{obj}/{rseed}.parquet",
            policy=config["evaluation"]["base_policy"],
            tseed=config["training"]["seeds"],
            obj=jobs.eval_objects(config),
            rseed=config["evaluation"]["seeds"],
        ),
    output:
        targets=HARD_TARGETS,
    params:
        rollouts=lambda wc: f"results/rollouts/{config['evaluation']['base_policy']}",
        pool=lambda wc: json.dumps(jobs.eval_objects(config)),
        threshold=config["evaluation"]["hard_threshold"],
        unseen=int(config["failure_driven"]["include_unseen"]),
        seen=lambda wc: json.dumps(
            jobs.seen_objects(config, config["training"]["policies"][config["evaluation"]["base_policy"]]["dataset"])
        ),
        categories=lambda wc: json.dumps({o: OBJECTS[o]["category"] for o in jobs.eval_objects(config)}, sort_keys=True),
        episodes=lambda wc: json.dumps({e: OBJECTS[s["object"]]["category"] for e, s in EPISODES.items()}),
        pairing=config["failure_driven"]["pairing"],
        per_object=config["failure_driven"]["per_object"],
    log:
        "results/logs/hard_objects.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.report.hard_objects --rollouts {params.rollouts} --pool {params.pool:q} --threshold {params.threshold}"
        " --include-unseen {params.unseen} --seen {params.seen:q} --categories {params.categories:q}"
        " --episodes {params.episodes:q} --pairing {params.pairing} --per-object {params.per_object}"
        " --out {output.targets} > {log} 2>&1"


rule report:
    """The paper's tables for this benchmark (Table 1: failure episodes by method; Table 2: hard objects; appendix:
    all episodes, ID/OOD), mean and spread over training seeds, with plots."""
    input:
        rollouts=jobs.rollout_outputs(config),
        hard=HARD_TARGETS if jobs.uses_failure_driven(config) else [],
    output:
        md="results/report/policies.md",
        table1=report(
            "results/report/table1_failure_episodes.csv", caption="../workflow/report/table1.rst", category="Policies"
        ),
        table2=report(
            "results/report/table2_hard_objects.csv", caption="../workflow/report/table2.rst", category="Policies"
        ),
        appendix=report(
            "results/report/appendix_all_episodes.csv", caption="../workflow/report/policies.rst", category="Policies"
        ),
        progress=report(
            "results/report/progress_all_episodes.csv", caption="../workflow/report/progress.rst", category="Policies"
        ),
        plot=report(
            "results/report/policies_success.png", caption="../workflow/report/policies.rst", category="Policies"
        ),
        hard_plot=report(
            "results/report/hard_objects.png", caption="../workflow/report/table2.rst", category="Policies"
        ),
    params:
        base=config["evaluation"]["base_policy"] or "none",
        policies=lambda wc: as_json(jobs.policy_meta(config)),
        hard=lambda wc, input: f"--hard {input.hard}" if input.hard else "",
        threshold=config["evaluation"]["hard_threshold"],
    log:
        "results/logs/report.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.report --rollouts results/rollouts --base {params.base} --policies {params.policies:q}"
        " {params.hard} --hard-threshold {params.threshold} --out-dir results/report > {log} 2>&1"
