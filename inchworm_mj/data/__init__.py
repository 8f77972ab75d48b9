"""Example data: a foot trace made by the simulator with known friction (see docs/friction.md)."""
