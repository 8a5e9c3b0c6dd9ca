rule objects:
    """One object-library entry: canonical mesh, MJCF, drop test in MuJoCo, thumbnail."""
    input:
        mesh=lambda wc: [OBJECTS[wc.obj]["file"]] if OBJECTS[wc.obj]["source"] == "file" else [],
    output:
        obj=directory(paths.OBJECT),
    params:
        spec=get_object_spec,
    log:
        paths.log("objects", "{obj}"),
    benchmark:
        paths.benchmark("objects", "{obj}")
    threads: 1
    # the source episodes' objects are on the path to the base policy; the rest of the library waits
    priority: lambda wc: 10 if wc.obj in EPISODE_OBJECTS else 0
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.objects build --spec {params.spec:q} --out {output.obj} > {log} 2>&1"


rule object_library:
    """Index and contact sheet of the whole library."""
    input:
        objs=expand(paths.OBJECT, obj=OBJECTS),
    output:
        index=paths.LIBRARY,
        sheet=report(
            paths.report("object_library.png"),
            caption="../workflow/report/object_library.rst",
            category="Object library",
        ),
    log:
        paths.log("object_library"),
    benchmark:
        paths.benchmark("object_library")
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../envs/sim.yaml"
    shell:
        "python -m pose6daug.objects sheet --out-json {output.index} --out-png {output.sheet} {input.objs} > {log} 2>&1"
