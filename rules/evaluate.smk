rule rollout:
    """Rollouts of one trained policy on one object (policy in the loop, RGB views only, RoboCasa's success rule):
    the policy type its folder records (pose6daug.learn.policies.registry): gr00t_flow, lerobot:<type> or the expert.
    """
    wildcard_constraints:
        policy=policy_ids(expert=False),
    input:
        policy=paths.POLICY,
        obj=paths.OBJECT,
    output:
        table=paths.ROLLOUT,
    params:
        rollout=lambda wc: as_json(jobs.rollout_params(config)),
    log:
        paths.log("rollout", "{policy}/{tseed}/{obj}/{rseed}"),
    benchmark:
        paths.benchmark("rollout", "{policy}/{tseed}/{obj}/{rseed}")
    threads: 1
    # the base policy's rollouts are on the path to the failure-driven pairs; the other policies' wait for the
    # pairs' episodes and trainings
    priority: lambda wc: 10 if wc.policy == config["evaluation"]["base_policy"] else 1
    resources:
        mem_mb=3000,
        runtime=60,
    conda:
        "../envs/learn.yaml"
    shell:
        "python -m pose6daug.learn.rollout --policy {input.policy} --object {input.obj} --seed {wildcards.rseed}"
        " --params {params.rollout:q} --out {output.table} > {log} 2>&1"


use rule rollout as rollout_expert with:
    # the scripted expert (the evaluation path's oracle) is off the path to the base policy's rollouts: it waits
    wildcard_constraints:
        policy=policy_ids(expert=True),
    log:
        paths.log("rollout_expert", "{policy}/{tseed}/{obj}/{rseed}"),
    benchmark:
        paths.benchmark("rollout_expert", "{policy}/{tseed}/{obj}/{rseed}")
    priority: 0


HARD_OBJECTS = selection.hard_objects_params(config, OBJECTS)
RESCALE_COMPAT = selection.pairing_rescale_compat(config)  # rescale mode -> reports, for the variants' own pairs


checkpoint hard_objects:
    """Failure-driven target choice: the base policy's rollouts over the evaluation objects mark the hard ones
    (success <= evaluation.hard_threshold, or never seen in training), each paired with source episodes of its
    category; datasets with hard_* sources augment for these pairs."""
    input:
        rollouts=selection.base_rollout_outputs(config),  # exactly the script reads: stale files never enter
        expert=selection.expert_selection_outputs(config),
        compat=selection.pairing_compat_outputs(config),
        rescale_compat=sum(RESCALE_COMPAT.values(), []),
    output:
        targets=paths.HARD_TARGETS,
    params:
        pool=HARD_OBJECTS["pool"],
        threshold=config["evaluation"]["hard_threshold"],
        unseen=int(config["failure_driven"]["include_unseen"]),
        seen=HARD_OBJECTS["seen"],
        categories=HARD_OBJECTS["categories"],
        episodes=HARD_OBJECTS["episodes"],
        pairing=config["failure_driven"]["pairing"],
        per_object=config["failure_driven"]["per_object"],
        rescale=config["swap"]["rescale_mode"],
        rescale_compat=as_json(RESCALE_COMPAT),
    log:
        paths.log("hard_objects"),
    benchmark:
        paths.benchmark("hard_objects")
    threads: 1
    priority: 10  # on the path to the base policy's rollouts and the failure-driven pairs
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/report.yaml"
    shell:
        # The rollout files reach the script through a pipe from the shell's printf builtin (no exec, so no
        # argument-length limit): a large config has tens of thousands of them.
        "printf '%s\\n' {input.rollouts:q} | python -m pose6daug.report.hard_objects --rollouts -"
        " --pool {params.pool:q} --threshold {params.threshold:q} --include-unseen {params.unseen:q}"
        " --seen {params.seen:q} --categories {params.categories:q} --episodes {params.episodes:q}"
        " --pairing {params.pairing:q} --per-object {params.per_object:q} --compat {input.compat:q}"
        " --rescale-mode {params.rescale:q} --rescale-compat {params.rescale_compat:q}"
        " --expert-rollouts {input.expert:q} --out {output.targets} > {log} 2>&1"


rule report:
    """The paper's tables for this benchmark (Table 1: failure episodes by method; Table 2: hard objects; appendix:
    all episodes, ID/OOD), mean and spread over training seeds, Wilson 95% intervals over rollouts, paired
    comparisons on shared placements (comparisons.csv), with plots."""
    input:
        rollouts=get_report_rollouts,  # exactly the script reads: stale files never enter
        hard=paths.HARD_TARGETS if jobs.uses_failure_driven(config) else [],
    output:
        md=paths.report("policies.md"),
        table1=report(
            paths.report("table1_failure_episodes.csv"),
            caption="../workflow/report/table1.rst",
            category="Policies",
        ),
        table2=report(
            paths.report("table2_hard_objects.csv"), caption="../workflow/report/table2.rst", category="Policies"
        ),
        appendix=report(
            paths.report("appendix_all_episodes.csv"),
            caption="../workflow/report/policies.rst",
            category="Policies",
        ),
        progress=report(
            paths.report("progress_all_episodes.csv"),
            caption="../workflow/report/progress.rst",
            category="Policies",
        ),
        plot=report(
            paths.report("policies_success.png"), caption="../workflow/report/policies.rst", category="Policies"
        ),
        hard_plot=report(
            paths.report("hard_objects.png"), caption="../workflow/report/table2.rst", category="Policies"
        ),
        comparisons=report(
            paths.report("comparisons.csv"), caption="../workflow/report/comparisons.rst", category="Policies"
        ),
        rollouts=paths.report("rollouts.csv"),
        ablation_md=paths.report("ablation.md"),
        ablation_csv=paths.report("ablation.csv"),
    params:
        base=config["evaluation"]["base_policy"] or "none",
        policies=lambda wc: as_json(jobs.policy_meta(config)),
        hard=lambda wc, input: ["--hard", input.hard] if input.hard else [],
        threshold=config["evaluation"]["hard_threshold"],
        primary=as_json(config["evaluation"]["primary_comparisons"]),
        ablation=as_json(config["evaluation"]["ablation"]),
        seen=as_json(config["evaluation"]["seen_controls"]),
        out_dir=lambda wc, output: os.path.dirname(output.md),
    log:
        paths.log("report"),
    benchmark:
        paths.benchmark("report")
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/report.yaml"
    shell:
        # the rollout files through a pipe, as in hard_objects
        "printf '%s\\n' {input.rollouts:q} | python -m pose6daug.report --rollouts - --base {params.base:q}"
        " --policies {params.policies:q} {params.hard:q} --hard-threshold {params.threshold:q}"
        " --primary {params.primary:q} --ablation {params.ablation:q} --seen-controls {params.seen:q}"
        " --out-dir {params.out_dir:q}"
        " > {log} 2>&1"
