rule augment:
    """One augmented episode: the target follows the source object's pose, perturbed by the seed, rendered in every
    camera and composited over the plates; qc.json says whether it passed the grasp and penetration checks."""
    input:
        ep=rules.episode.output.ep,
        poses=rules.poses.output.poses,
        plates=rules.plates.output.plates,
        target="results/objects/{target}",
    output:
        aug=report(
            directory("results/augmented/{ep}/{target}/{seed}"),
            patterns=["{kind}.png", "{kind}.mp4"],
            caption="../workflow/report/augmented.rst",
            category="Augmented episodes",
            labels={"episode": "{ep}", "target": "{target}", "seed": "{seed}"},
        ),
    params:
        swap=get_swap_params,
    log:
        "results/logs/augment/{ep}/{target}/{seed}.log",
    benchmark:
        "results/benchmarks/augment/{ep}/{target}/{seed}.tsv"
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


rule augment_batch:
    """Several augmented episodes of one source episode in one job (swap.per_job > 1): the same folders as rule
    augment writes, one at a time and atomically, then the manifest listing them; a rerun after a crash keeps the
    folders already written."""
    input:
        ep=rules.episode.output.ep,
        poses=rules.poses.output.poses,
        plates=rules.plates.output.plates,
        targets=lambda wc: sorted({f"results/objects/{t}" for t, _ in BATCHES[int(wc.batch)]}),
    output:
        manifest="results/augmented/{ep}/batch_{batch}.json",
    params:
        jobs=lambda wc: json.dumps(BATCHES[int(wc.batch)]),
        swap=get_swap_params,
    log:
        "results/logs/augment_batch/{ep}/{batch}.log",
    benchmark:
        "results/benchmarks/augment_batch/{ep}/{batch}.tsv"
    threads: 1
    priority: 5  # the failure-driven pairs wait for them, after the base policy
    resources:
        mem_mb=3000,
        runtime=lambda wc: 10 * len(BATCHES[int(wc.batch)]),
    conda:
        "../envs/swap.yaml"
    shell:
        "python -m pose6daug.swap.augment --episode {input.ep} --poses {input.poses} --plates {input.plates}"
        " --jobs {params.jobs:q} --objects results/objects --out-root results/augmented/{wildcards.ep}"
        " --manifest {output.manifest} --params {params.swap:q} > {log} 2>&1"
