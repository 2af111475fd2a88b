#!/usr/bin/env python3
"""Reads a `lagoon mission` output directory with the official `mcap` reader: every JSON
message of `mission.mcap` decodes, log times never go back, the topics are the five the
README lists (four JSON, `/tf` protobuf; `foxglove_check.py` checks those against the
official schemas), and the planner events match `events.csv`. Prints a JSON summary last.

    .venv/bin/python scripts/interop/mission_mcap_check.py OUT_DIR
"""

import csv
import json
import sys
from collections import Counter
from pathlib import Path

from mcap.reader import make_reader

TOPICS = {"/mission/apads", "/mission/amussels", "/planner/events", "/planner/cycles", "/tf"}


def main():
    out = Path(sys.argv[1])
    counts, last_ns, events = Counter(), 0, []
    with open(out / "mission.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic for c in summary.channels.values()}
        assert topics == TOPICS, topics
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert message.log_time >= last_ns, "log times go back"
            last_ns = message.log_time
            counts[channel.topic] += 1
            if channel.topic == "/tf":
                assert schema.encoding == "protobuf", schema.encoding
                continue
            assert schema.encoding == "jsonschema", schema.encoding
            data = json.loads(message.data)
            if channel.topic == "/planner/events":
                e = data["event"]
                events.append((e["kind"], e["amussel"], round(e["t_s"], 6)))
    with open(out / "events.csv") as f:
        rows = [(r["event"], int(r["amussel"]), round(float(r["t_s"]), 6)) for r in csv.DictReader(f)]
    assert events == rows, (events[:5], rows[:5])
    print(json.dumps({"messages": dict(counts), "events": len(events), "last_log_time_s": last_ns / 1e9}))


if __name__ == "__main__":
    main()
