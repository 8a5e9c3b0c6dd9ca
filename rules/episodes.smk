rule episode:
    """A source episode: the scripted expert in the Counter-to-Cabinet scene, kept only if it succeeds,
    rendered in every camera from the recorded simulator states."""
    wildcard_constraints:
        ep=episode_ids("expert"),
    input:
        obj=get_episode_object_dir,
    output:
        ep=directory(paths.EPISODE),
    params:
        spec=get_episode_spec,
    log:
        paths.log("episode", "{ep}"),
    benchmark:
        paths.benchmark("episode", "{ep}")
    threads: 1
    priority: 10  # on the path to the base policy's rollouts and the failure-driven pairs
    resources:
        mem_mb=3000,
        runtime=20,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.sources.expert --spec {params.spec:q} --object-dir {input.obj} --out {output.ep} > {log} 2>&1"


rule import_episode:
    """A source episode made outside the project's scene, by the importer of its source
    (pose6daug.sources.registry): a demo of a robosuite, robomimic or MimicGen HDF5 file replayed in its own model
    and rendered with depth and labels, or an episode folder in the contract (any simulator, a calibrated RGB-D rig)
    validated and copied."""
    wildcard_constraints:
        ep=imported_episode_ids(),
    input:
        src=lambda wc: jobs.source_input(config, wc.ep),
    output:
        ep=directory(paths.EPISODE),
    params:
        kind=lambda wc: jobs.episode_kind(EPISODES[wc.ep]),
        spec=lambda wc: as_json(jobs.import_spec(config, wc.ep)),
    log:
        paths.log("import_episode", "{ep}"),
    benchmark:
        paths.benchmark("import_episode", "{ep}")
    threads: 1
    priority: 10
    resources:
        mem_mb=3000,
        runtime=20,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.sources {params.kind:q} --spec {params.spec:q} --out {output.ep} > {log} 2>&1"
