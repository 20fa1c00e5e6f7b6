"""Reading a YAML file with one-line errors (pure Python: no pydrake)."""

import yaml


def read_yaml(path, what: str, error=ValueError):
    """The parsed YAML of ``path``; ``error(...)`` naming ``what`` (e.g.
    "world file") if it is missing or not valid YAML."""
    try:
        with open(path) as f:
            return yaml.safe_load(f)
    except FileNotFoundError:
        raise error(f"{what} {path!s} does not exist")
    except yaml.YAMLError as e:
        raise error(f"{what} {path!s} is not valid YAML: {str(e).splitlines()[0]}")
