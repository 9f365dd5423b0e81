"""``hybridroute schema``: the JSON Schema of the spec format."""

from __future__ import annotations

from hybridroute import jsonout

from .app import exit_on_error


@exit_on_error
def schema() -> None:
    """Print the JSON Schema of the spec format (version 1).

    Save it and point your editor at it, e.g. for the YAML language server put
    `# yaml-language-server: $schema=hybridroute-spec.json` at the top of a spec.

    Example:  hybridroute schema > hybridroute-spec.json

    The schema checks the shape of a spec (types, required and unknown fields, allowed values);
    hybridroute reduce or check also checks its meaning (declared names, Fix(Phi), ...).
    Exit codes: 0 printed; 3 an internal error (a bug).
    """
    from hybridroute.spec.format import json_schema

    print(jsonout.dumps(json_schema()))
