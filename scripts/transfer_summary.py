#!/usr/bin/env python3
"""The table of the transfer study in docs/results.md, from docs/figures/transfer/table.csv (written by
scripts/transfer.sh): per arm and controller, after LEARN seconds of learning (default 300),
over joints 1-3, the ranges of the RMS e at the end of learning (its last 19 s, as long as a
frozen phase measures), of the frozen error on the training reference and on the five held-out
references relative to PD alone, relative to the end of learning, of the held-out SMSE, and how
many held-out (joint, reference) cells meet all three targets (<= 1.5 x the end of learning,
<= 0.1 x PD alone, SMSE <= 0.05: the run's two model claims). Standard library only."""
import csv
import sys

learn = sys.argv[1] if len(sys.argv) > 1 else "300"
rows = list(csv.DictReader(open("docs/figures/transfer/table.csv")))


def span(rs, key, fmt):
    if not rs or not all(r[key] for r in rs):
        return "—"
    xs = [float(r[key]) for r in rs]
    return f"{fmt.format(min(xs))}–{fmt.format(max(xs))}"


def ok(r):
    return (r["ratio_to_learning_end"] and float(r["ratio_to_learning_end"]) <= 1.5
            and float(r["ratio_to_pd"]) <= 0.1 and r["smse"] and float(r["smse"]) <= 0.05)


print("| arm | controller | end of learning, RMS e (mrad) | frozen, training / PD "
      "| held-out / PD | held-out / end of learning | held-out SMSE "
      "| held-out cells meeting all three |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for arm in ["two_link", "three_link", "puma560"]:
    for ctl in ["gradient_arm", "gradient_shared", "gradient_arm_rbf", "law10_e_de", "law10_arm", "robust_arm",
                "law10_arm_rbf"]:
        sel = [r for r in rows if r["arm"] == arm and r["controller"] == ctl
               and r["learn_s"] == learn and int(r["joint"]) <= 3]
        if not sel:
            continue
        lr = [r for r in sel if r["reference"] == "learning"]
        tr = [r for r in sel if r["reference"] == "train"]
        held = [r for r in sel if r["learn"] == "false" and r["reference"] != "train"]
        status = sel[0]["status"]
        passed = sum(1 for r in held if ok(r))
        cells = f"{passed}/{len(held)}" if status == "completed" else status
        print(f"| {arm} | {ctl} | {span(lr, 'learning_end_rms_e_mrad', '{:.1f}')} "
              f"| {span(tr, 'ratio_to_pd', '{:.3f}')} | {span(held, 'ratio_to_pd', '{:.3f}')} "
              f"| {span(held, 'ratio_to_learning_end', '{:.2f}')} | {span(held, 'smse', '{:.3g}')} "
              f"| {cells} |")
