"""The C. elegans connectome as a GraphML file netobs reads.

    pip install --no-deps cect xlrd
    python examples/python/celegans_graph.py results/celegans/celegans.graphml

Source: L. R. Varshney, B. L. Chen, E. Paniagua, D. H. Hall and D. B. Chklovskii,
"Structural properties of the Caenorhabditis elegans neuronal network", PLoS
Comput. Biol. 7, e1001066 (2011), as shipped in the OpenWorm ConnectomeToolbox
(PyPI `cect`, MIT) as `cect/data/NeuronConnect.xls`: columns Neuron 1, Neuron 2,
Type, Nbr. Chemical synapses are the rows of type S and Sp (Neuron 1 sends to
Neuron 2; the R and Rp rows are the same synapses seen from the receiver, and
NMJ rows go to muscles); gap junctions are the EJ rows (listed both ways). The
file gives 279 neurons, 2194 directed chemical connections (6394 synapses) and
514 gap-junction pairs (3 EJ rows of a neuron with itself are left out).

The GraphML (METHOD.md §13: an arc j → i means neuron i reads neuron j) has one arc
per ordered pair that any synapse joins, with the edge attributes `chemical`
(synapses from source to target), `gap` (gap junctions between the two, the same
both ways) and `weight` = chemical + gap. A pair whose two arcs carry the same
data (gap junctions only, or as many chemical synapses each way) is written as
one undirected edge. `--weight chemical` reads the chemical network alone (an arc
without chemical synapses is then no arc). Neurons are in alphabetical order. The
output is written byte for byte the same on every run.
"""

from __future__ import annotations

import os
import sys
from collections import defaultdict
from pathlib import Path


def read(path: Path) -> tuple[dict[tuple[str, str], float], dict[frozenset[str], float]]:
    import xlrd

    sheet = xlrd.open_workbook(str(path)).sheet_by_index(0)
    chemical: dict[tuple[str, str], float] = defaultdict(float)
    gap: dict[frozenset[str], float] = {}
    for r in range(1, sheet.nrows):
        a, b, kind, count = (sheet.cell_value(r, c) for c in range(4))
        if kind in ("S", "Sp"):
            chemical[(a, b)] += count
        elif kind == "EJ" and a != b:
            pair = frozenset((a, b))
            if pair in gap and gap[pair] != count:
                raise SystemExit(f"EJ {a}-{b} is listed with {gap[pair]} and {count} junctions")
            gap[pair] = count
    return dict(chemical), gap


def number(v: float) -> str:
    return str(int(v)) if v == int(v) else repr(v)


def graphml(chemical: dict[tuple[str, str], float], gap: dict[frozenset[str], float]) -> str:
    neurons = sorted({n for pair in chemical for n in pair} | {n for pair in gap for n in pair})
    lines = [
        '<?xml version="1.0" encoding="utf-8"?>',
        "<!-- C. elegans neurons: Varshney et al., PLoS Comput. Biol. 7, e1001066 (2011), from the PyPI package",
        "     cect (OpenWorm ConnectomeToolbox), NeuronConnect.xls; made by examples/python/celegans_graph.py.",
        "     An arc j -> i: neuron i reads neuron j. chemical: synapses j -> i; gap: gap junctions of the pair. -->",
        '<graphml xmlns="http://graphml.graphdrawing.org/xmlns">',
        '  <key id="w" for="edge" attr.name="weight" attr.type="double"/>',
        '  <key id="c" for="edge" attr.name="chemical" attr.type="double"><default>0</default></key>',
        '  <key id="g" for="edge" attr.name="gap" attr.type="double"><default>0</default></key>',
        '  <graph id="celegans" edgedefault="directed">',
    ]
    lines += [f'    <node id="{n}"/>' for n in neurons]
    pairs = sorted({tuple(sorted(p)) for p in chemical} | {tuple(sorted(p)) for p in gap})

    def edge(s: str, t: str, c: float, g: float, undirected: bool) -> str:
        data = f'<data key="w">{number(c + g)}</data>'
        if c:
            data += f'<data key="c">{number(c)}</data>'
        if g:
            data += f'<data key="g">{number(g)}</data>'
        flag = ' directed="false"' if undirected else ""
        return f'    <edge source="{s}" target="{t}"{flag}>{data}</edge>'

    for a, b in pairs:
        g = gap.get(frozenset((a, b)), 0.0)
        ab, ba = chemical.get((a, b), 0.0), chemical.get((b, a), 0.0)
        if ab == ba:
            lines.append(edge(a, b, ab, g, True))
            continue
        if ab + g:
            lines.append(edge(a, b, ab, g, False))
        if ba + g:
            lines.append(edge(b, a, ba, g, False))
    lines += ["  </graph>", "</graphml>", ""]
    return "\n".join(lines)


def main() -> None:
    import cect

    source = Path(os.path.dirname(cect.__file__)) / "data" / "NeuronConnect.xls"
    chemical, gap = read(source)
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "celegans.graphml")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(graphml(chemical, gap))
    neurons = {n for pair in chemical for n in pair} | {n for pair in gap for n in pair}
    print(f"{out}: {len(neurons)} neurons, {len(chemical)} chemical connections "
          f"({int(sum(chemical.values()))} synapses), {len(gap)} gap-junction pairs")


if __name__ == "__main__":
    main()
