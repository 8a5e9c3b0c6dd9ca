rule mimicgen:
    """One MimicGen-style attempt: the source's subtask segments transformed to the target's perturbed pose and
    executed in physics; a valid (successful) attempt holds a full simulator-rendered episode, every attempt an
    attempt.json (yield and CPU seconds)."""
    input:
        ep=rules.episode.output.ep,
        poses=rules.poses.output.poses,
        target="results/objects/{target}",
    output:
        out=directory("results/baselines/mimicgen/{ep}/{target}/{attempt}"),
    params:
        mimicgen=get_mimicgen_params,
    log:
        "results/logs/mimicgen/{ep}/{target}/{attempt}.log",
    benchmark:
        "results/benchmarks/mimicgen/{ep}/{target}/{attempt}.tsv"
    threads: 1
    priority: 5  # the failure-driven pairs wait for them, after the base policy
    resources:
        mem_mb=3000,
        runtime=15,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.baselines.mimicgen --episode {input.ep} --poses {input.poses} --target {input.target}"
        " --attempt {wildcards.attempt} --params {params.mimicgen:q} --out {output.out} > {log} 2>&1"


rule edit2d:
    """Per-view 2D editing baseline (stands in for VACE): every camera and frame edited on its own, a 2D
    reference image of the target pasted into the source mask's box over the plate, under the robot."""
    input:
        ep=rules.episode.output.ep,
        poses=rules.poses.output.poses,
        plates=rules.plates.output.plates,
        target="results/objects/{target}",
    output:
        out=directory("results/baselines/edit2d/{ep}/{target}/{seed}"),
    params:
        swap=get_swap_params,
    log:
        "results/logs/edit2d/{ep}/{target}/{seed}.log",
    benchmark:
        "results/benchmarks/edit2d/{ep}/{target}/{seed}.tsv"
    threads: 1
    priority: 5  # the failure-driven pairs wait for them, after the base policy
    resources:
        mem_mb=3000,
        runtime=10,
    conda:
        "../envs/swap.yaml"
    shell:
        "python -m pose6daug.baselines.edit2d --episode {input.ep} --poses {input.poses} --plates {input.plates}"
        " --target {input.target} --seed {wildcards.seed}"
        " --params {params.swap:q} --out {output.out} > {log} 2>&1"
