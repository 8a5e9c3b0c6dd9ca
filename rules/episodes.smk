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


rule import_hdf5:
    """A source episode from a demo of a robosuite, robomimic or MimicGen HDF5 file: replayed in the dataset's own
    environment (its env args and model XML), rendered in the chosen cameras with depth and labels."""
    wildcard_constraints:
        ep=episode_ids("hdf5"),
    input:
        hdf5=lambda wc: EPISODES[wc.ep]["hdf5"],
    output:
        ep=directory(paths.EPISODE),
    params:
        spec=lambda wc: as_json(jobs.import_spec(config, wc.ep)),
    log:
        paths.log("import_hdf5", "{ep}"),
    benchmark:
        paths.benchmark("import_hdf5", "{ep}")
    threads: 1
    priority: 10
    resources:
        mem_mb=3000,
        runtime=20,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.sources.hdf5 --spec {params.spec:q} --out {output.ep} > {log} 2>&1"


rule import_folder:
    """A source episode from an episode folder in the contract made elsewhere (any simulator, a calibrated RGB-D
    rig): validated, then copied as it is."""
    wildcard_constraints:
        ep=episode_ids("folder"),
    input:
        path=lambda wc: EPISODES[wc.ep]["path"],
    output:
        ep=directory(paths.EPISODE),
    params:
        category=lambda wc: EPISODES[wc.ep].get("object_category", ""),
    log:
        paths.log("import_folder", "{ep}"),
    benchmark:
        paths.benchmark("import_folder", "{ep}")
    threads: 1
    priority: 10
    resources:
        mem_mb=2000,
        runtime=10,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.sources.folder --episode {wildcards.ep} --path {input.path:q}"
        # --category=VALUE: an empty category (meta.json's) stays one word
        " --category={params.category:q} --out {output.ep} > {log} 2>&1"
