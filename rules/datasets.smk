rule dataset_part:
    """One part of a dataset source (the source episodes, or one method's episodes, static or for the
    failure-driven pairs; dataset_parts.per_job episodes a part) as a LeRobot dataset of its valid episodes, encoded
    once for every dataset that lists the source; sources.json records which episodes went in and why the others
    did not."""
    input:
        entries=lambda wc: get_part_source(wc)[0],  # folders, or the manifests of the batches writing them
    output:
        part=directory(paths.PART),
    wildcard_constraints:
        source="|".join(DATASET_SOURCES),
        part=r"\d+",
    params:
        entries=lambda wc: get_part_source(wc)[1],
    log:
        paths.log("dataset_part", "{source}/{part}"),
    benchmark:
        paths.benchmark("dataset_part", "{source}/{part}")
    threads: 1
    priority: 10  # on the path to the base policy's rollouts and the failure-driven pairs
    resources:
        mem_mb=4000,
        runtime=30,
    conda:
        "../envs/learn.yaml"
    shell:
        # the entries through a pipe from the shell's printf builtin (no argument-length limit), as in hard_objects
        "printf '%s\\n' {params.entries:q} | python -m pose6daug.learn.dataset part --source {wildcards.source}"
        " --out {output.part:q} --entries - > {log} 2>&1"


rule dataset:
    """A LeRobot v3.0 dataset assembled from its sources' parts in order (config section datasets) with lerobot's
    aggregate_datasets: the encoded video is copied, not re-encoded; sources.json records which episodes went in.
    """
    input:
        parts=get_dataset_parts,
    output:
        dataset=directory(paths.DATASET),
    log:
        paths.log("dataset", "{name}"),
    benchmark:
        paths.benchmark("dataset", "{name}")
    threads: 1
    priority: 10  # on the path to the base policy's rollouts and the failure-driven pairs
    resources:
        mem_mb=4000,
        runtime=30,
    conda:
        "../envs/learn.yaml"
    shell:
        "python -m pose6daug.learn.dataset assemble --name {wildcards.name} --repo-id pose6daug/{wildcards.name}"
        " --out {output.dataset:q} --parts {input.parts:q} > {log} 2>&1"


rule export_robomimic:
    """A dataset's episodes as one robomimic HDF5 file (data/demo_i: obs/<cam>_image, the robot's state, actions,
    states; env_args), for robomimic's and MimicGen's own training tools."""
    input:
        dataset=paths.DATASET,
    output:
        hdf5=paths.EXPORT,
    log:
        paths.log("export_robomimic", "{name}"),
    benchmark:
        paths.benchmark("export_robomimic", "{name}")
    threads: 1
    resources:
        mem_mb=4000,
        runtime=20,
    conda:
        "../envs/learn.yaml"
    shell:
        "python -m pose6daug.learn.export --dataset {input.dataset:q} --out {output.hdf5:q} > {log} 2>&1"
