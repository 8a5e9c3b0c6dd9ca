rule quality:
    """Quality of one augmented episode of any method: fidelity against the simulator's re-render, cross-view and
    temporal consistency, penetration, physics replay, cost.  {seed} is the attempt number for mimicgen."""
    input:
        aug=get_method_input,
        ep=paths.EPISODE,
        poses=paths.POSES,
        shared=get_quality_shared,
        target=paths.OBJECT.format(obj="{target}"),
    output:
        json=paths.QUALITY,
    params:
        quality=lambda wc: as_json(jobs.quality_params(config)),
        shared=lambda wc, input: [f"{d}/{n}.json" for d, n in zip(input.shared, ("poses", "plates"))],
        folder=get_method_output,
    log:
        paths.log("quality", "{method}/{ep}/{target}/{seed}"),
    benchmark:
        paths.benchmark("quality", "{method}/{ep}/{target}/{seed}")
    threads: 1
    resources:
        mem_mb=4000,
        runtime=15,
    conda:
        "../envs/swap.yaml"
    shell:
        "python -m pose6daug.quality --episode {params.folder:q} --method {wildcards.method}"
        " --source {input.ep} --target {input.target} --shared {params.shared:q}"
        " --params {params.quality:q} --out {output.json} > {log} 2>&1"


rule quality_report:
    """Aggregate table of augmentation quality by method (and the swap's renderer)."""
    input:
        get_quality_outputs,
    output:
        md=paths.report("augmentation_quality.md"),
        csv=report(
            paths.report("augmentation_quality.csv"),
            caption="../workflow/report/augmentation_quality.rst",
            category="Augmentation quality",
        ),
    params:
        prefix=lambda wc, output: os.path.splitext(output.md)[0],
    log:
        paths.log("quality_report"),
    benchmark:
        paths.benchmark("quality_report")
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/report.yaml"
    shell:
        "python -m pose6daug.quality.report --inputs {input:q} --out-prefix {params.prefix:q}" " > {log} 2>&1"
