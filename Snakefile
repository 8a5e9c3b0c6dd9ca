# Pose6DAug: turn successful robot episodes into new multi-view demonstrations by swapping the object in 3D.
#
# Path scheme (all outputs under results/, see DESIGN.md):
#   results/objects/{obj}/              object library entry: canonical mesh, MJCF, info.json, thumbnail
#   results/objects/library.json        index of the library
#   results/report/object_library.png   contact sheet of the library
#   results/episodes/{ep}/              source episode: frames (rgb, depth, seg), cameras, trajectory, preview
#   results/poses/{ep}/                 object pose trajectories (simulator, kinematic), grasp interval, errors
#   results/plates/{ep}/                background plates: the object erased and filled, per camera
#   results/compat/{ep}.json           which library targets fit the episode's grasp (scales, reasons), per seed
#   results/augmented/{ep}/{target}/{seed}/   augmented episode (source layout) + augment.json, qc.json, previews
#   results/baselines/mimicgen/{ep}/{target}/{attempt}/   MimicGen-style attempt: attempt.json (+ episode if valid)
#   results/baselines/edit2d/{ep}/{target}/{seed}/         per-view 2D editing baseline (source layout)
#   results/quality/{method}/{ep}/{target}/{seed}.json     quality of one augmented episode (any method)
#   results/report/augmentation_quality.{md,csv}           quality, yield, rejections by QC check and cost by method
#   results/report/compatibility.{md,csv}                   every library target against every episode's grasp
#   results/dataset_parts/{source}/{k}/    part k of one dataset source, encoded once (LeRobot v3.0) + sources.json
#   results/datasets/{name}/                LeRobot v3.0 dataset assembled from parts + sources.json
#   results/policies/{policy}/{seed}/       trained policy: checkpoint.pt (weights_only), train.json
#   results/rollouts/{policy}/{seed}/{obj}/{rseed}.parquet   per-rollout outcomes (+ a few rollout videos)
#   results/report/policies.{md}, policies_{success,recovery}.csv   success, turnover, class recovery
#   results/logs/{rule}/{wildcards}.log       stderr and stdout of each job
#   results/benchmarks/{rule}/{wildcards}.tsv  wall time and memory of each job
#
# Usage: snakemake -n (dry run) | snakemake --cores 2 | snakemake results/episodes/ep000 | snakemake --lint


from pathlib import Path

from snakemake.utils import min_version

from pose6daug.core.settings import ConfigError
from pose6daug.plan.config import workflow_config

min_version("9.0")


# config.yaml of the working directory, or a preset (--config preset=test|paper|...): validated against
# workflow/schemas/config.schema.yaml, defaults filled in, every stage's settings checked; --config and --configfile
# values override it key by key.
try:
    _config = workflow_config(config, workdir=Path("."), presets=Path(workflow.basedir) / "workflow" / "presets")
except ConfigError as e:
    raise WorkflowError(str(e))
config.clear()
config.update(_config)


onstart:
    # Probe the OpenGL backend once for this machine's jobs (each would otherwise spend ~0.5 s on it); jobs on
    # other hosts probe for themselves (pose6daug.core.runtime.configure_gl).
    try:
        from pose6daug.core.runtime import configure_gl

        configure_gl()
    except ImportError:  # jobs in their own conda environments
        pass


include: "rules/common.smk"
include: "rules/objects.smk"
include: "rules/episodes.smk"
include: "rules/poses.smk"
include: "rules/plates.smk"
include: "rules/augment.smk"
include: "rules/baselines.smk"
include: "rules/quality.smk"
include: "rules/datasets.smk"
include: "rules/train.smk"
include: "rules/evaluate.smk"


rule all:
    input:
        rules.object_library.output.index,
        expand("results/episodes/{ep}", ep=EPISODES),
        expand("results/poses/{ep}", ep=jobs.swap_episodes(config)),  # other episodes' on demand (failure-driven pairs)
        expand("results/plates/{ep}", ep=jobs.swap_episodes(config)),
        jobs.augmented_outputs(config),
        jobs.baseline_outputs(config),
        rules.compat_report.output,
        rules.quality_report.output if config["quality"]["enabled"] else [],
        expand("results/datasets/{name}", name=config["datasets"]),
        expand(
            "results/policies/{policy}/{tseed}", policy=config["training"]["policies"], tseed=config["training"]["seeds"]
        ),
        rules.report.output if config["training"]["policies"] else [],
    default_target: True
