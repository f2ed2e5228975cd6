# topgrasp: meshes -> views -> grasps -> physics labels -> templates -> sets -> models -> Table 5.
# Thin by design: the config, its validation, the rule files and the final target.
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


wildcard_constraints:
    object="[A-Za-z0-9_-]+",


include: "workflow/rules/common.smk"
include: "workflow/rules/meshes.smk"
include: "workflow/rules/views.smk"
include: "workflow/rules/grasps.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/templates.smk"
include: "workflow/rules/dataset.smk"


onstart:
    import sys

    from topgrasp import tracking

    tracking.start_invocation(config, " ".join(sys.argv))


onsuccess:
    from topgrasp import tracking

    tracking.end_invocation("FINISHED")


onerror:
    from topgrasp import tracking

    tracking.end_invocation("FAILED")


rule all:
    input:
        "results/catalog.csv",
        DATA_OUTPUTS,
        "results/dataset/stats.csv",
    default_target: True
