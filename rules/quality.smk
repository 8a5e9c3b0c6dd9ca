rule quality:
    """Quality of one augmented episode of any method: fidelity against the simulator's re-render, cross-view and
    temporal consistency, penetration, physics replay, cost.  {seed} is the attempt number for mimicgen."""
    input:
        aug=get_method_input,
        ep=rules.episode.output.ep,
        poses=rules.poses.output.poses,
        shared=get_quality_shared,
        target="results/objects/{target}",
    output:
        json="results/quality/{method}/{ep}/{target}/{seed}.json",
    params:
        quality=lambda wc: as_json(jobs.quality_params(config)),
        shared=lambda wc, input: [f"{d}/{n}.json" for d, n in zip(input.shared, ("poses", "plates"))],
        folder=get_method_output,
    log:
        "results/logs/quality/{method}/{ep}/{target}/{seed}.log",
    benchmark:
        "results/benchmarks/quality/{method}/{ep}/{target}/{seed}.tsv"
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
        md="results/report/augmentation_quality.md",
        csv=report(
            "results/report/augmentation_quality.csv",
            caption="../workflow/report/augmentation_quality.rst",
            category="Augmentation quality",
        ),
    log:
        "results/logs/quality_report.log",
    benchmark:
        "results/benchmarks/quality_report.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/report.yaml"
    shell:
        "python -m pose6daug.quality.report --inputs {input:q} --out-prefix results/report/augmentation_quality"
        " > {log} 2>&1"
