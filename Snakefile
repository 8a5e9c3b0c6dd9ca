# Pose6DAug: turn successful robot episodes into new multi-view demonstrations by swapping the object in 3D.
#
# Every output is under results/; its path scheme is pose6daug/plan/paths.py (what each folder holds: DESIGN.md).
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
        expand(paths.EPISODE, ep=EPISODES),
        expand(paths.POSES, ep=jobs.swap_episodes(config)),  # other episodes' on demand (failure-driven pairs)
        expand(paths.PLATES, ep=jobs.swap_episodes(config)),
        jobs.augmented_outputs(config),
        jobs.baseline_outputs(config),
        rules.compat_report.output,
        rules.quality_report.output if config["quality"]["enabled"] else [],
        expand(paths.DATASET, name=config["datasets"]),
        expand(paths.POLICY, policy=config["training"]["policies"], tseed=config["training"]["seeds"]),
        rules.report.output if config["training"]["policies"] else [],
    default_target: True
