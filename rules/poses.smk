rule poses:
    """The object's 6D pose trajectory of a source episode: simulator truth and kinematic rigid coupling, the grasp
    interval, the error of one against the other, and the gripper's finger-pad points per frame (as the episode
    records them; computed once, shared by every target and seed, so the swap itself needs no simulator).  It reads
    the episode alone."""
    input:
        ep=paths.EPISODE,
    output:
        poses=directory(paths.POSES),
    log:
        paths.log("poses", "{ep}"),
    benchmark:
        paths.benchmark("poses", "{ep}")
    threads: 1
    priority: 5  # the failure-driven pairs wait for them, after the base policy
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.swap.poses --episode {input.ep} --out {output.poses}" " > {log} 2>&1"
