"""The benchmark scripts' one table: each row printed as it is measured, and kept for
``results/benchmarks.csv`` (``run_all.py`` gathers every script's rows)."""

from __future__ import annotations


def header() -> None:
    """The table's header line."""
    print(f"{'benchmark':<62} {'value':>10} {'unit':<6} {'target':<9} note")


class Rows(list):
    """The rows a script measured (dicts with ``benchmark, value, unit, target, note``)."""

    def add(self, name: str, value: float, unit: str, target: str = "", note: str = "") -> None:
        """Keep one row and print it at once (a long run shows its progress)."""
        self.append({"benchmark": name, "value": value, "unit": unit, "target": target, "note": note})
        print(f"{name:<62} {value:>10.4g} {unit:<6} {target:<9} {note}", flush=True)
