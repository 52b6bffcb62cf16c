#!/usr/bin/python3
"""mocarc on ACL's own metric, beside ACL 2.1's quoted figures, in one run.

For the clips of issue 17 (four CMU, three Bandai), at 1 cm, 0.1 cm and 0.01 cm on ACL's 3 cm
shell (End Sites counted as joints), prints mocarc's bytes per frame, the share of ACL's, the
largest shell error reached (cm) and the decode speed of `mocarc bench` (one thread), then the
same tolerances on joint positions (--shell-distance 0) for the joint-metric figures.

Usage: bench/acl_shell_metric.py MOCARC CORPUS [--joints-only | --shell-only | --markdown]
  MOCARC: the mocarc binary; CORPUS: the corpus folder (cmu/ and bandai1/ in it).
  --markdown: both metrics, printed as the table of docs/performance.md ("Joint and shell
  metric"), then the range of each precision's share of ACL's bytes and largest shell error.
"""
import json
import subprocess
import sys

# ACL 2.1, medium compression level, 3 cm shell, End Sites as bones, B/frame (issue 17: measured
# with ACL's own tool on this machine).
ACL = {
    "02_01": (30.67, 68.93, 100.45),
    "09_01": (44.09, 80.81, 113.29),
    "09_12": (32.41, 67.60, 99.07),
    "05_02": (33.60, 65.04, 95.81),
    "dataset-1_walk_normal_001": (48.93, 75.27, 102.52),
    "dataset-1_kick_normal_001": (37.99, 65.86, 92.63),
    "dataset-1_dance-short_normal_001": (44.08, 68.59, 98.56),
}
GROUPS = [  # (units, centimetres per unit, files under CORPUS)
    ("cmu", 2.54 / 0.45, ["cmu/02_01.bvh", "cmu/09_01.bvh", "cmu/09_12.bvh", "cmu/05_02.bvh"]),
    ("cm", 1.0, ["bandai1/dataset-1_walk_normal_001.bvh", "bandai1/dataset-1_kick_normal_001.bvh",
                 "bandai1/dataset-1_dance-short_normal_001.bvh"]),
]
PRECISIONS = ["1cm", "0.1cm", "0.01cm"]


def bench(mocarc, corpus, units, files, tolerance, shell):
    cmd = [mocarc, "bench", "--units", units, "--tolerance", tolerance, "--shell-distance", shell,
           "--json"] + [f"{corpus}/{f}" for f in files]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode not in (0, 1):
        sys.exit(f"{' '.join(cmd)}: exit {run.returncode}: {run.stderr}")
    if run.stderr:
        sys.stderr.write(run.stderr)
    return json.loads(run.stdout)["clips"]


def label(name):
    return f"CMU {name}" if name[0].isdigit() else "Bandai " + name.removeprefix("dataset-1_")


def markdown(mocarc, corpus):
    """The page's table: per clip, joints at three precisions, then the shell beside ACL."""
    per_frame, shell_err = {}, {}
    for shell in ("0", "3cm"):
        for i, precision in enumerate(PRECISIONS):
            for units, cm, files in GROUPS:
                for c in bench(mocarc, corpus, units, files, precision, shell):
                    if "error" in c:
                        sys.exit(f"{c['name']} at {precision}, shell {shell}: {c['error']}")
                    per_frame[(c["name"], shell, i)] = c["stored_bytes"] / c["frames"]
                    if shell != "0":
                        shell_err.setdefault(i, []).append(c["metric_max_err"] * cm)
                        if c["metric_max_err"] * cm > float(precision[:-2]):
                            sys.exit(f"{c['name']} at {precision}: a frame past the bound")
    head = ["clip"] + [f"joints {p[:-2]} cm" for p in PRECISIONS]
    for p in PRECISIONS:
        head += [f"shell {p[:-2]} cm", "ACL", "share"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    shares = {}
    for name, acl in ACL.items():
        row = [label(name)] + [f"{per_frame[(name, '0', i)]:.2f}" for i in range(3)]
        for i in range(3):
            ours = per_frame[(name, "3cm", i)]
            shares.setdefault(i, []).append(ours / acl[i])
            row += [f"{ours:.2f}", f"{acl[i]:.2f}", f"{ours / acl[i]:.1%}"]
        print("| " + " | ".join(row) + " |")
    print()
    for i, p in enumerate(PRECISIONS):
        print(f"{p}: share of ACL {min(shares[i]):.1%} to {max(shares[i]):.1%}; largest shell "
              f"error {min(shell_err[i]):.4f} to {max(shell_err[i]):.4f} cm")


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    if len(args) != 2:
        sys.exit(__doc__)
    mocarc, corpus = args
    if "--markdown" in sys.argv:
        markdown(mocarc, corpus)
        return
    metrics = [("3cm", "ACL's metric: 3 cm shell"), ("0", "joint positions")]
    if "--joints-only" in sys.argv:
        metrics = metrics[1:]
    if "--shell-only" in sys.argv:
        metrics = metrics[:1]
    for shell, title in metrics:
        print(f"\n{title}")
        print(f"{'clip':34s} {'target':>7s} {'B/frame':>8s} {'ACL':>7s} {'share':>6s} "
              f"{'err_cm':>8s} {'within':>6s} {'dec_fps':>9s}")
        ratios = []
        for i, precision in enumerate(PRECISIONS):
            limit_cm = float(precision[:-2])
            for units, cm, files in GROUPS:
                for c in bench(mocarc, corpus, units, files, precision, shell):
                    if "error" in c:
                        print(f"{c['name']:34s} {precision:>7s} failed: {c['error']}")
                        continue
                    per_frame = c["stored_bytes"] / c["frames"]
                    acl = ACL[c["name"]][i]
                    err_cm = c["metric_max_err"] * cm
                    fps = 1e6 / c["decode_us_per_frame"] if c["decode_us_per_frame"] > 0 else 0
                    if shell != "0":
                        ratios.append(per_frame / acl)
                    print(f"{c['name']:34s} {precision:>7s} {per_frame:8.2f} {acl:7.2f} "
                          f"{per_frame / acl:6.1%} {err_cm:8.4f} "
                          f"{'yes' if err_cm <= limit_cm else 'NO':>6s} {fps:9.0f}")
        if ratios:
            print(f"share of ACL's bytes: worst {max(ratios):.1%}, "
                  f"mean {sum(ratios) / len(ratios):.1%} over {len(ratios)} clip-precisions")


if __name__ == "__main__":
    main()
