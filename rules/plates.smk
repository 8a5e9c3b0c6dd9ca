rule plates:
    """Background plates of a source episode: the object erased in every camera and frame, the hole filled from
    other frames, then by depth reprojection from other frames and views, then by inpainting (computed once)."""
    input:
        ep=paths.EPISODE,
    output:
        plates=directory(paths.PLATES),
    params:
        dilate_px=config["plates"]["dilate_px"],
        reprojection_frames=config["plates"]["reprojection_frames"],
        model_render="--model-render" if config["plates"]["model_render"] else "--no-model-render",
    log:
        paths.log("plates", "{ep}"),
    benchmark:
        paths.benchmark("plates", "{ep}")
    threads: 1
    priority: 5  # the failure-driven pairs wait for them, after the base policy
    resources:
        mem_mb=4000,
        runtime=10,
    conda:
        "../envs/swap.yaml"
    shell:
        "python -m pose6daug.swap.plates --episode {input.ep} --out {output.plates}"
        " --dilate-px {params.dilate_px:q} --reprojection-frames {params.reprojection_frames:q} {params.model_render:q} > {log} 2>&1"
