#!/usr/bin/python3
"""Reads a run.h5 with h5py + numpy only, the way an analyst would, and checks it against expectations given on the
command line (tests/io/run_file_test.cpp derives them from engine::kBodySampleFields and its synthetic record).
Prints OK and exits 0 when every check passes; prints the failures and exits 1 otherwise. Schema: docs/output.md."""
import argparse
import sys

import h5py
import numpy as np


def parse_arguments():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("file")
    parser.add_argument("--schema-version", type=int, required=True)
    parser.add_argument("--compress-min-bytes", type=int, required=True,
                        help="datasets at least this large must be chunked with shuffle + deflate")
    parser.add_argument("--deflate-level", type=int, required=True)
    parser.add_argument("--body", action="append", default=[], metavar="NAME:SAMPLES",
                        help="a body, in file order, with its sample count")
    parser.add_argument("--field", action="append", default=[], metavar="NAME:WIDTH:UNIT",
                        help="a body dataset, in file order")
    parser.add_argument("--events", type=int, required=True, help="number of events")
    parser.add_argument("--event-column", action="append", default=[], metavar="NAME:UNIT",
                        help="an /events column, in file order; UNIT - for a string column")
    parser.add_argument("--value", action="append", default=[], metavar="DATASET:ROW:COLUMN=VALUE",
                        help="an exact value; DATASET relative to the root, COLUMN 0 for 1-D datasets")
    parser.add_argument("--attr", action="append", default=[], metavar="NAME=VALUE", help="a root attribute")
    parser.add_argument("--interpenetration", type=int, required=True, help="number of /interpenetration rows")
    parser.add_argument("--segments", action="append", default=[], metavar="BODY:COUNT",
                        help="a body's number of track segments")
    parser.add_argument("--component-list", action="append", default=[], metavar="BODY:ROW=A,B",
                        help="the components of a body's segment, split on newlines")
    return parser.parse_args()


def decode(value):
    return value.decode("utf-8") if isinstance(value, (bytes, np.bytes_)) else value


def check_layout(dataset, arguments, failures):
    """Large datasets chunked and compressed, small ones contiguous (docs/output.md, "How the file is written")."""
    if dataset.nbytes >= arguments.compress_min_bytes:
        if dataset.chunks is None or dataset.compression != "gzip" or not dataset.shuffle \
                or dataset.compression_opts != arguments.deflate_level:
            failures.append(f"{dataset.name}: {dataset.nbytes} bytes but chunks={dataset.chunks} "
                            f"compression={dataset.compression} {dataset.compression_opts} shuffle={dataset.shuffle}")
    elif dataset.chunks is not None:
        failures.append(f"{dataset.name}: {dataset.nbytes} bytes but chunked {dataset.chunks}")


def check_bodies(file, arguments, failures):
    bodies = [(name, int(samples)) for name, samples in (b.rsplit(":", 1) for b in arguments.body)]
    fields = [(name, int(width), unit) for name, width, unit in (f.split(":", 2) for f in arguments.field)]
    if list(file["bodies"]) != [name for name, _ in bodies]:
        failures.append(f"/bodies holds {list(file['bodies'])}, expected {[name for name, _ in bodies]}")
    for body_name, samples in bodies:
        group = file["bodies"][body_name]
        if list(group) != [name for name, _, _ in fields] + ["segments"]:
            failures.append(f"{group.name} holds {list(group)}")
        for name, width, unit in fields:
            dataset = group[name]
            shape = (samples,) if width == 1 else (samples, width)
            if dataset.shape != shape or dataset.dtype != np.float64:
                failures.append(f"{dataset.name}: {dataset.dtype} {dataset.shape}, expected float64 {shape}")
            if decode(dataset.attrs["unit"]) != unit:
                failures.append(f"{dataset.name}: unit {decode(dataset.attrs['unit'])!r}, expected {unit!r}")
            if not decode(dataset.attrs["description"]):
                failures.append(f"{dataset.name}: no description")
            check_layout(dataset, arguments, failures)


def check_events(file, arguments, failures):
    """The event columns are parallel 1-D datasets: one dict of numpy arrays, what pandas.DataFrame takes."""
    columns = [tuple(c.split(":", 1)) for c in arguments.event_column]
    group = file["events"]
    if list(group) != [name for name, _ in columns]:
        failures.append(f"/events holds {list(group)}, expected {[name for name, _ in columns]}")
    table = {name: group[name][()] for name in group}
    for name, unit in columns:
        column = table[name]
        if column.shape != (arguments.events,):
            failures.append(f"/events/{name}: shape {column.shape}, expected ({arguments.events},)")
        if unit == "-":
            string_info = h5py.check_string_dtype(group[name].dtype)
            if string_info is None or string_info.length is None or string_info.length < 1:
                failures.append(f"/events/{name}: dtype {column.dtype}, expected fixed-length strings")
        elif column.dtype != np.float64 or decode(group[name].attrs["unit"]) != unit:
            failures.append(f"/events/{name}: {column.dtype} in {decode(group[name].attrs.get('unit'))!r}, "
                            f"expected float64 in {unit!r}")


def check_segments(file, arguments, failures):
    """/bodies/<name>/segments: parallel columns t_start_s [k], com_in_vehicle_m [k,3], components [k]."""
    for spec in arguments.segments:
        body, count = spec.rsplit(":", 1)
        group = file["bodies"][body]["segments"]
        count = int(count)
        expected = {"t_start_s": (count,), "com_in_vehicle_m": (count, 3), "components": (count,)}
        for name, shape in expected.items():
            if group[name].shape != shape:
                failures.append(f"{group[name].name}: shape {group[name].shape}, expected {shape}")
    for spec in arguments.component_list:
        location, expected = spec.split("=", 1)
        body, row = location.rsplit(":", 1)
        names = decode(file["bodies"][body]["segments"]["components"][int(row)]).splitlines()
        if names != expected.split(","):
            failures.append(f"/bodies/{body}/segments/components[{row}]: {names}, expected {expected.split(',')}")


def check_interpenetration(file, arguments, failures):
    """/interpenetration: parallel columns, present (possibly with 0 rows) in every file."""
    group = file["interpenetration"]
    rows = arguments.interpenetration
    for name in ("t_s", "depth_m", "body_inside", "body_solid", "component_solid", "vertex_F_m"):
        shape = (rows, 3) if name == "vertex_F_m" else (rows,)
        if group[name].shape != shape:
            failures.append(f"{group[name].name}: shape {group[name].shape}, expected {shape}")
    for name in ("t_s", "depth_m", "vertex_F_m"):
        if decode(group[name].attrs["unit"]) != name.rsplit("_", 1)[-1]:
            failures.append(f"{group[name].name}: unit {decode(group[name].attrs['unit'])!r}")
    if file.attrs["deepest_interpenetration_vertex_F_m"].shape != (3,):
        failures.append("deepest_interpenetration_vertex_F_m is not a [3] attribute")


def check_values(file, arguments, failures):
    for spec in arguments.value:
        location, expected = spec.split("=", 1)
        name, row, column = location.rsplit(":", 2)
        dataset = file[name]
        value = dataset[int(row)] if dataset.ndim == 1 else dataset[int(row), int(column)]
        if dataset.dtype.kind == "S":
            if decode(value) != expected:
                failures.append(f"{name}[{row}]: {decode(value)!r}, expected {expected!r}")
        elif float(value) != float(expected):  # exact: the C++ side prints the shortest round-trip decimal
            failures.append(f"{name}[{row},{column}]: {float(value)!r}, expected {float(expected)!r}")


def check_attributes(file, arguments, failures):
    if file.attrs["schema_version"] != arguments.schema_version:
        failures.append(f"schema_version {file.attrs['schema_version']}, expected {arguments.schema_version}")
    for spec in arguments.attr:
        name, expected = spec.split("=", 1)
        value = decode(file.attrs[name])
        if isinstance(value, str):
            matches = value == expected
        elif isinstance(value, np.integer):
            matches = int(value) == int(expected)
        else:
            matches = float(value) == float(expected)
        if not matches:
            failures.append(f"attribute {name}: {value!r}, expected {expected!r}")


def main():
    arguments = parse_arguments()
    failures = []
    with h5py.File(arguments.file, "r") as file:
        check_attributes(file, arguments, failures)
        check_bodies(file, arguments, failures)
        check_events(file, arguments, failures)
        check_values(file, arguments, failures)
        check_segments(file, arguments, failures)
        check_interpenetration(file, arguments, failures)
    if failures:
        print("\n".join(failures))
        return 1
    print(f"OK: {len(arguments.body)} bodies x {len(arguments.field)} fields, {arguments.events} events, "
          f"{len(arguments.value)} values, {len(arguments.attr)} attributes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
