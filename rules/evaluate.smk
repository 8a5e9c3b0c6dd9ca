rule rollout:
    """Rollouts of one trained policy on one object (policy in the loop, RGB views only, RoboCasa's success rule)."""
    input:
        policy="results/policies/{policy}/{tseed}",
        obj="results/objects/{obj}",
    output:
        table="results/rollouts/{policy}/{tseed}/{obj}/{rseed}.parquet",
    params:
        rollout=lambda wc: json.dumps(
            {"width": config["render"]["width"], "height": config["render"]["height"]} | config["evaluation"]["params"],
            sort_keys=True,
        ),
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
        "python -m pose6daug.rollout --policy {input.policy} --object {input.obj} --seed {wildcards.rseed}"
        " --params {params.rollout:q} --out {output.table} > {log} 2>&1"


rule report:
    """Success rates (ID, OOD, average), turnover and class recovery by policy, mean and spread over seeds."""
    input:
        rollout_outputs(),
    output:
        md="results/report/policies.md",
        success=report(
            "results/report/policies_success.csv", caption="../workflow/report/policies.rst", category="Policies"
        ),
        recovery=report(
            "results/report/policies_recovery.csv", caption="../workflow/report/recovery.rst", category="Policies"
        ),
        plot=report(
            "results/report/policies_success.png", caption="../workflow/report/policies.rst", category="Policies"
        ),
    params:
        base=config["evaluation"]["base_policy"] or "none",
        hard=config["evaluation"]["hard_threshold"],
    log:
        "results/logs/report.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.metrics --rollouts results/rollouts --base {params.base}"
        " --hard-threshold {params.hard} --out-prefix results/report/policies > {log} 2>&1"
