"""Where the particle filter's step spends its time, by part (docs/PERFORMANCE.md).

    python benches/compare/step_profile.py [BINARY] [-- EVAL ARGS]

Samples `BINARY eval` (default `target/release/sensor-search`, built with the release profile's line
tables) with `perf record`, maps every sample of the filter's worker thread through its inlining chain
(`addr2line -i`) and attributes it to the innermost part of the step it lies in: the Gaussian draw
(normal.rs), the model's sines (`sine`/`sin_cos` inside kuramoto.rs, or a model file's program.rs), the
rest of f (kuramoto.rs; rossler.rs with its coupling, network.rs; a model file's interpreted operations,
program.rs, and its loads and sums, file_model.rs), the ancestor gather (gather.rs), resampling (resample.rs), the weight update (weights.rs), the Euler
update with its loads and stores (particles.rs), the estimate's dot products (filter.rs). Needs perf and
binutils' addr2line.
"""

import collections
import re
import subprocess
import sys
import tempfile
from pathlib import Path

DEFAULT_EVAL = ["--graph", "chain15", "--sensors", "1,15", "--runs", "3", "--threads", "1"]
# Classified by the first rule whose file is in a sample's inlining chain (and, when given, one of whose
# functions is too).
PARTS = [
    ("Gaussian draw", ["normal.rs"], None),
    ("f: sines", ["kuramoto.rs", "program.rs"], ["sine", "sin_cos"]),
    ("f: differences, sums, ω", ["kuramoto.rs"], None),
    ("f: Rössler", ["rossler.rs", "network.rs"], None),
    ("f: model file, interpreted operations", ["program.rs"], None),
    ("f: model file, loads and sums", ["file_model.rs"], None),
    ("ancestor gather", ["gather.rs"], None),
    ("resampling", ["resample.rs"], None),
    ("likelihood, exp, normalise", ["weights.rs"], None),
    ("Euler update, loads, stores", ["particles.rs"], None),
]


def main() -> None:
    args = sys.argv[1:]
    split = args.index("--") if "--" in args else len(args)
    binary = Path(args[0] if split > 0 else "target/release/sensor-search").resolve()
    eval_args = args[split + 1:] or DEFAULT_EVAL
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        subprocess.run(["perf", "record", "-q", "-F", "2000", "-o", str(data), str(binary), "eval", *eval_args,
                        "--quiet", "--json", str(Path(tmp) / "eval.json")], check=True)
        script = subprocess.run(["perf", "script", "-i", str(data), "--show-mmap-events", "-F", "comm,ip"],
                                check=True, capture_output=True, text=True).stdout
    # The text mapping: runtime start and file offset, and the segment's vaddr − offset.
    mapping = next(re.search(r"\[(0x[0-9a-f]+)\(0x[0-9a-f]+\) @ (0x[0-9a-f]+) ", line)
                   for line in script.splitlines() if "MMAP" in line and str(binary) in line and "r-xp" in line)
    start, offset = int(mapping.group(1), 16), int(mapping.group(2), 16)
    headers = subprocess.run(["readelf", "-lW", str(binary)], check=True, capture_output=True, text=True).stdout
    segment = next(line.split() for line in headers.splitlines() if "LOAD" in line and "R E" in line)
    shift = int(segment[2], 16) - int(segment[1], 16)
    ips = [int(line.split()[1], 16) for line in script.splitlines()
           if line.split()[:1] == ["netobs-worker-0"] and len(line.split()) == 2]
    addresses = "\n".join(hex(ip - start + offset + shift) for ip in ips) + "\n"
    chains = subprocess.run(["addr2line", "-i", "-f", "-a", "-e", str(binary)], input=addresses, check=True,
                            capture_output=True, text=True).stdout
    estimate_lines = {str(n) for n, text in enumerate(Path("crates/filter/src/filter.rs").read_text().splitlines(), 1)
                      if "lanes::dot(&self.weights" in text}
    counts: collections.Counter[str] = collections.Counter()
    outlined = 0
    for sample in chains.split("0x")[1:]:
        lines = sample.splitlines()[1:]
        # The chain's last name is the function the sample's code was compiled in: the multiversioned step,
        # a gather.rs kernel with its own target features, or code outlined at the baseline CPU.
        dispatched = "step_dispatch" in lines[-2] or Path(lines[-1].rsplit(":", 1)[0]).name == "gather.rs"
        functions = {re.sub(r"<.*", "", name).rsplit("::", 1)[-1] for name in lines[0::2]}
        frames = [line.rsplit(":", 1) for line in lines[1::2]]
        names = {Path(file).name for file, _ in frames}
        part = next((label for label, files, inner in PARTS
                     if names & set(files) and (inner is None or functions & set(inner))), None)
        if part is None:
            in_step = any(Path(f).name == "filter.rs" for f, _ in frames)
            estimate = any(Path(f).name == "filter.rs" and line in estimate_lines for f, line in frames)
            part = "estimate x̂ (dot products)" if estimate else "rest of the step" if in_step else "outside the step"
        counts[part] += 1
        outlined += part != "outside the step" and not dispatched
    total = sum(counts.values())
    print(f"{binary} eval {' '.join(eval_args)}: {total} samples of the filter thread")
    print("| part | samples | share |")
    print("|---|---|---|")
    for part, n in counts.most_common():
        print(f"| {part} | {n} | {100 * n / total:.1f} % |")
    # Code of the step that is not inlined into its multiversioned dispatch function runs at the baseline
    # ISA (SSE2) whatever the CPU.
    print(f"step samples outside the dispatched step function (baseline ISA): {outlined}")


if __name__ == "__main__":
    main()
