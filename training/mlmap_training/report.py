"""Writing a driver's results: `<stem>.json`, `<stem>.md` (the table), and the table on stdout."""

from __future__ import annotations

import json
import os


def write_report(out_dir: str, stem: str, data: dict, table: str) -> None:
    with open(os.path.join(out_dir, f"{stem}.json"), "w") as f:
        json.dump(data, f, indent=2)
    with open(os.path.join(out_dir, f"{stem}.md"), "w") as f:
        f.write(table)
    print(table)
