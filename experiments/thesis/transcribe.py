#!/usr/bin/env python3
"""Transcribe thesis Tables 1-19 from the thesis's text into one CSV per table.

Run once, from this folder:  python3 transcribe.py ../../../shared/thesis/000_5a315bd22bb85670.txt

Each table's tab-separated lines (as the text prints them: caption line "Table N - title",
then its rows up to the first line without a tab) become the CSV's rows, cell for cell,
padded to the widest row; nothing is computed or reformatted, so a cell reads as the
thesis prints it ("-5.116 (0.416)***", "[0.006]", "433.3%", ".93"). The significance
legend lines ("*** p < 0.001 ...") are not part of the tables. tables.toml indexes the files
with the thesis section and line each comes from; the test thesis_tables.rs checks them.
"""
import csv
import re
import sys

lines = open(sys.argv[1], encoding="utf-8").read().split("\n")
for i, line in enumerate(lines):
    m = re.match(r"^\s*Table (\d+)\s*[-\u2013]\s*(.*)$", line)
    if not m:
        continue
    rows, j = [], i + 1
    while j < len(lines) and not (rows and "\t" not in lines[j]):
        if "\t" in lines[j]:
            rows.append([c.strip() for c in lines[j].split("\t")])
        j += 1
    width = max(len(r) for r in rows)
    # Trailing empty cells of the widest rows are layout, not data.
    while all(len(r) < width or r[width - 1] == "" for r in rows):
        width -= 1
    with open(f"table_{int(m.group(1)):02}.csv", "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        for r in rows:
            w.writerow((r + [""] * width)[:width])
    print(f"table_{int(m.group(1)):02}.csv: {len(rows)} rows, {width} columns (text line {i + 1}: {m.group(2).strip()})")
