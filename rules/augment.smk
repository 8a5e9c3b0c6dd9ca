rule augment:
    """One augmented episode: the target follows the source object's pose, perturbed by the seed, rendered in every
    camera and composited over the plates; qc.json says whether it passed the grasp and penetration checks."""
    input:
        ep=paths.EPISODE,
        poses=paths.POSES,
        plates=paths.PLATES,
        target=paths.OBJECT.format(obj="{target}"),
    output:
        aug=report(
            directory(jobs.method_folder("pose6daug", "{ep}", "{target}", "{seed}")),
            patterns=["{kind}.png", "{kind}.mp4"],
            caption="../workflow/report/augmented.rst",
            category="Augmented episodes",
            labels={"episode": "{ep}", "target": "{target}", "seed": "{seed}"},
        ),
    params:
        swap=get_swap_params,
    log:
        paths.log("augment", "{ep}/{target}/{seed}"),
    benchmark:
        paths.benchmark("augment", "{ep}/{target}/{seed}")
    threads: 1
    priority: 5  # the failure-driven pairs wait for them, after the base policy
    resources:
        mem_mb=3000,
        runtime=10,
    conda:
        "../envs/swap.yaml"
    shell:
        "python -m pose6daug.swap.augment --episode {input.ep} --poses {input.poses} --plates {input.plates}"
        " --target {input.target} --seed {wildcards.seed}"
        " --params {params.swap:q} --out {output.aug} > {log} 2>&1"


use rule augment as augment_variant with:
    # a variant of the swap for the ablation (core.methods: swap_raycast_fit, ...): the variant's renderer and
    # rescale over section swap (get_swap_params reads {variant})
    output:
        aug=directory(paths.ABLATION),
    wildcard_constraints:
        variant="|".join(VARIANTS),
    log:
        paths.log("augment_variant", "{variant}/{ep}/{target}/{seed}"),
    benchmark:
        paths.benchmark("augment_variant", "{variant}/{ep}/{target}/{seed}")


rule compat:
    """Which library targets fit an episode's grasp, before any rendering: every target planned against the
    episode and put through the swap's grasp checks (height, width, penetration, pads at grasp onset, pose), for
    each perturbation seed, with the scales it would need; the failure-driven pairing pairs only fitting targets.
    """
    input:
        ep=paths.EPISODE,
        poses=paths.POSES,
        targets=expand(paths.OBJECT, obj=OBJECTS),
    output:
        compat=paths.COMPAT,
    params:
        objects=lambda wc, input: os.path.dirname(input.targets[0]),  # the library's folder
        targets=as_json(list(OBJECTS)),
        seeds=as_json(selection.compat_seeds(config)),
        swap=get_swap_params,
    log:
        paths.log("compat", "{ep}"),
    benchmark:
        paths.benchmark("compat", "{ep}")
    threads: 1
    priority: 5  # the failure-driven pairing waits for them
    resources:
        mem_mb=1500,
        runtime=10,
    conda:
        "../envs/swap.yaml"
    shell:
        "python -m pose6daug.swap.compat --episode {input.ep} --poses {input.poses} --objects {params.objects:q}"
        " --targets {params.targets:q} --seeds {params.seeds:q} --params {params.swap:q} --out {output.compat}"
        " > {log} 2>&1"


use rule compat as compat_rescale with:
    # the compatibility under another rescale mode than section swap's (an ablation variant's, such as
    # swap_raycast_fit): the failure-driven pairing pairs that variant by its own grasp checks
    output:
        compat=paths.COMPAT_RESCALE,
    log:
        paths.log("compat_rescale", "{rescale}/{ep}"),
    benchmark:
        paths.benchmark("compat_rescale", "{rescale}/{ep}")


rule compat_report:
    """The compatibility of every library target with every episode, as one table."""
    input:
        expand(paths.COMPAT, ep=EPISODES),
    output:
        md=paths.report("compatibility.md"),
        csv=paths.report("compatibility.csv"),
    params:
        prefix=lambda wc, output: os.path.splitext(output.md)[0],
    log:
        paths.log("compat_report"),
    benchmark:
        paths.benchmark("compat_report")
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/report.yaml"
    shell:
        "python -m pose6daug.report.compat --inputs {input:q} --out-prefix {params.prefix:q} > {log} 2>&1"


rule augment_batch:
    """Several augmented episodes of one source episode in one job (swap.per_job > 1): the same folders as rule
    augment writes, one at a time and atomically, then the manifest listing them; a rerun after a crash keeps the
    folders already written."""
    input:
        ep=paths.EPISODE,
        poses=paths.POSES,
        plates=paths.PLATES,
        targets=lambda wc: sorted({paths.OBJECT.format(obj=t) for t, _ in BATCHES[int(wc.batch)]}),
    output:
        manifest=paths.BATCH,
    params:
        jobs=lambda wc: json.dumps(BATCHES[int(wc.batch)]),
        objects=paths.OBJECTS,
        out_root=paths.AUGMENTED_ROOT,
        swap=get_swap_params,
    log:
        paths.log("augment_batch", "{ep}/{batch}"),
    benchmark:
        paths.benchmark("augment_batch", "{ep}/{batch}")
    threads: 1
    priority: 5  # the failure-driven pairs wait for them, after the base policy
    resources:
        mem_mb=3000,
        runtime=lambda wc: 10 * len(BATCHES[int(wc.batch)]),
    conda:
        "../envs/swap.yaml"
    shell:
        "python -m pose6daug.swap.augment --episode {input.ep} --poses {input.poses} --plates {input.plates}"
        " --jobs {params.jobs:q} --objects {params.objects:q} --out-root {params.out_root:q}"
        " --manifest {output.manifest} --params {params.swap:q} > {log} 2>&1"
