"""The tracker's report descriptor, decoded by an independent parser (hid-tools, the
kernel HID maintainers' tool): it must declare a vendor-defined application collection
whose numbered reports have exactly the sizes firmware/protocol's header declares.

usage: check_report_descriptor.py PRINT_REPORT_DESCRIPTOR_BINARY
"""
import json
import subprocess
import sys

import hidtools.hid

declared = json.loads(subprocess.run([sys.argv[1]], check=True, capture_output=True,
                                     text=True).stdout)
descriptor = hidtools.hid.ReportDescriptor.from_bytes(bytes.fromhex(declared["descriptor"]))
failures = 0


def check(ok, what):
    global failures
    print(("ok: " if ok else "FAIL: ") + what)
    failures += not ok


items = [(item.item, item.value) for item in descriptor.rdesc_items]
check(items[0] == ("Usage Page", 0xFF00), f"usage page is vendor-defined 0xFF00 ({items[0]})")
check(("Collection", 1) in items, "an application collection")
for kind, reports in (("input", descriptor.input_reports), ("feature", descriptor.feature_reports)):
    decoded = {str(report_id): report.size for report_id, report in reports.items()}
    check(decoded == declared[kind],
          f"{kind} reports (ID: bytes with the ID) decode as {decoded}, header says {declared[kind]}")
check(not descriptor.output_reports, "no output reports")
print(f"{failures} failed")
sys.exit(1 if failures else 0)
