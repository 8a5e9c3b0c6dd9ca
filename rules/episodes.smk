rule episode:
    """A source episode: the scripted expert in the Counter-to-Cabinet scene, kept only if it succeeds,
    rendered in every camera from the recorded simulator states."""
    input:
        obj=get_episode_object_dir,
    output:
        ep=directory("results/episodes/{ep}"),
    params:
        spec=get_episode_spec,
    log:
        "results/logs/episode/{ep}.log",
    benchmark:
        "results/benchmarks/episode/{ep}.tsv"
    threads: 1
    priority: 10  # on the path to the base policy's rollouts and the failure-driven pairs
    resources:
        mem_mb=3000,
        runtime=20,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.sim.episode --spec {params.spec:q} --object-dir {input.obj} --out {output.ep} > {log} 2>&1"
