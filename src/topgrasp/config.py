"""The pipeline's configuration outside Snakemake: the same schema, the same defaults.

workflow/schemas/config.schema.yaml is the one place where keys and defaults are written;
Snakemake validates config/*.yaml against it, and this module does the same for tests,
benchmarks and the command line, so no stage keeps defaults of its own."""

import copy
from pathlib import Path

import yaml

SCHEMA_PATH = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "config.schema.yaml"


def load_config(overrides: dict | None = None) -> dict:
    """The full config: `overrides` merged over nothing, validated, defaults filled in."""
    from snakemake.utils import validate  # the validator Snakemake itself uses

    config = copy.deepcopy(overrides or {})
    validate(config, str(SCHEMA_PATH))
    return config


def load_config_file(path, overrides: dict | None = None) -> dict:
    config = yaml.safe_load(Path(path).read_text()) or {}
    for key, value in (overrides or {}).items():
        config[key] = value
    return load_config(config)


if __name__ == "__main__":
    print(yaml.safe_dump(load_config(), sort_keys=False))
