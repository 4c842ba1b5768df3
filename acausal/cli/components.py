"""``acausal components``: list the registered component types, their ports and parameters."""

from __future__ import annotations

import json

from acausal.model.registry import describe_all


def add_parser(commands) -> None:
    """Register the ``components`` subcommand on the ``acausal`` subparsers."""
    parser = commands.add_parser("components", help="list the registered component types")
    parser.add_argument("--json", action="store_true")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    """Print every registered component type; returns the exit status."""
    described = describe_all()
    if arguments.json:
        print(json.dumps(described))
        return 0
    for name, info in described.items():
        ports = ", ".join(f"{p} ({d['domain']})" for p, d in info["ports"].items())
        print(f"{name}: {info['description']}")
        print(f"    ports: {ports or 'none'}")
        for parameter, data in info["parameters"].items():
            print(f"    {parameter} = {data['default']:g} {data['unit']}  {data['description']}")
    return 0
