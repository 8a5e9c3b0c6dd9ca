rule mimicgen:
    """One MimicGen-style attempt: the source's subtask segments transformed to the target's perturbed pose and
    executed in physics; a valid (successful) attempt holds a full simulator-rendered episode, every attempt an
    attempt.json (yield and CPU seconds)."""
    input:
        ep=paths.EPISODE,
        poses=paths.POSES,
        target=paths.OBJECT.format(obj="{target}"),
    output:
        out=directory(jobs.method_folder("mimicgen", "{ep}", "{target}", "{attempt}")),
    params:
        mimicgen=get_mimicgen_params,
    log:
        paths.log("mimicgen", "{ep}/{target}/{attempt}"),
    benchmark:
        paths.benchmark("mimicgen", "{ep}/{target}/{attempt}")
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
        ep=paths.EPISODE,
        poses=paths.POSES,
        plates=paths.PLATES,
        target=paths.OBJECT.format(obj="{target}"),
    output:
        out=directory(jobs.method_folder("edit2d", "{ep}", "{target}", "{seed}")),
    params:
        swap=get_swap_params,
    log:
        paths.log("edit2d", "{ep}/{target}/{seed}"),
    benchmark:
        paths.benchmark("edit2d", "{ep}/{target}/{seed}")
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
