#!/usr/bin/env python3
"""Summarises a `make fuzz` run: per target the executions, executions per second, libFuzzer's
coverage and feature counts, the edges covered in voxflow's reader sources (from
-print_coverage's COVERED_FUNC lines) and the result. Writes summary.csv; exits 1 on a finding."""
import csv
import re
import sys
from pathlib import Path

report = Path(sys.argv[1])
targets = sys.argv[2:]
# The source file each target exists to exercise (coverage is reported for it; byte_source.cpp,
# the bounded reading every binary reader shares, is added to the volume readers').
PRIMARY = {
    "workspace": ["modules/core/src/workspace.cpp", "modules/core/src/yaml_load.cpp"],
    "calibration": ["modules/lookingglass/src/calibration.cpp"],
    "nifti": ["modules/io/src/nifti_ccp4_readers.cpp"],
    "mrc": ["modules/io/src/nifti_ccp4_readers.cpp"],
    "nrrd": ["modules/io/src/nrrd_reader.cpp", "modules/io/src/header_fields.cpp"],
    "dat": ["modules/io/src/volume_readers.cpp", "modules/io/src/header_fields.cpp"],
    "vti": ["modules/vtk/src/vti_reader.cpp"],
    "tiff": ["modules/io/src/tiff_stack_reader.cpp"],
    "nanovdb": ["modules/io/src/nanovdb_reader.cpp"],
    "image": ["modules/io/src/image_io.cpp"],
    "metaimage": ["modules/vtk/src/readers.cpp"],
    "dicom": ["modules/dicom/src/dicom_structure.cpp", "modules/dicom/src/dicom_reader.cpp",
              "modules/dicom/src/siemens_csa.cpp"],
    "openvdb": ["modules/vdb/src/openvdb_reader.cpp"],
}
FUNC = re.compile(r"^(?:UN)?COVERED_FUNC: hits: \d+ edges: (\d+)/(\d+) .* (\S+):\d+$", re.M)
rows, failed = [], []
for t in targets:
    log = (report / f"{t}.log").read_text(errors="replace") if (report / f"{t}.log").exists() else ""
    rc = int((report / f"{t}.rc").read_text().strip() or 1) if (report / f"{t}.rc").exists() else 1
    execs = re.findall(r"stat::number_of_executed_units:\s*(\d+)", log)
    speed = re.findall(r"stat::average_exec_per_sec:\s*(\d+)", log)
    cov = re.findall(r"\bcov: (\d+) ft: (\d+)", log)
    covered = total = 0
    files = PRIMARY.get(t, []) + (["modules/io/src/byte_source.cpp"]
                                   if t in ("nifti", "mrc", "nrrd", "dat", "image", "nanovdb") else [])
    for m in FUNC.finditer(log):
        if any(m.group(3).endswith(f) for f in files):
            covered += int(m.group(1))
            total += int(m.group(2))
    finding = ""
    for pat in ("ERROR: AddressSanitizer", "runtime error:", "ERROR: LeakSanitizer", "ALARM: working on",
                "out-of-memory", "deadly signal", "uncaught exception", "Test unit written to"):
        if pat in log:
            finding = pat
            break
    ok = rc == 0 and not finding
    if not ok:
        failed.append(t)
    rows.append({
        "target": t,
        "executions": execs[-1] if execs else "0",
        "exec_per_s": speed[-1] if speed else "0",
        "libfuzzer_cov": cov[-1][0] if cov else "0",
        "features": cov[-1][1] if cov else "0",
        "reader_sources": " ".join(Path(f).name for f in files),
        "reader_edges_covered": covered,
        "reader_edges_total": total,
        "reader_edge_coverage": f"{100.0 * covered / total:.1f}%" if total else "n/a",
        "result": "ok" if ok else f"FAILED ({finding or 'exit ' + str(rc)})",
    })
with open(report / "summary.csv", "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0].keys()) if rows else ["target"])
    w.writeheader()
    w.writerows(rows)
print(f"{'target':<12} {'executions':>11} {'exec/s':>7} {'cov':>6} {'reader edges':>14}  result")
for r in rows:
    edges = f"{r['reader_edges_covered']}/{r['reader_edges_total']}"
    print(f"{r['target']:<12} {r['executions']:>11} {r['exec_per_s']:>7} {r['libfuzzer_cov']:>6} "
          f"{edges:>14}  {r['result']}")
print(f"summary: {report / 'summary.csv'}")
if failed:
    print("fuzz findings in: " + ", ".join(failed) + f" (logs: {report}/TARGET.log)")
    sys.exit(1)
