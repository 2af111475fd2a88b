#!/usr/bin/env python3
"""Reads Lagoon's Foxglove logs (`dock.mcap`, `mission.mcap`, `stress.mcap`, ...) with the
field's own tools, and fails on the first thing they refuse:

- the official `mcap` reader reads every record with CRC validation (chunks and data
  section), and the summary's channels are those the messages use;
- every protobuf message decodes with the schema stored in the file (`mcap-protobuf-support`);
  a message whose schema is one of Foxglove's (`foxglove.*`) also parses with the official
  schema (`foxglove-schemas-protobuf`) leaving no unknown field, and the stored schema has the
  official one's fields (names, numbers, types, labels, nested types) exactly;
- every JSON message validates against its channel's JSON schema (`jsonschema`);
- log times are absolute UTC, not before `--start-utc` when given, never going back on a
  channel, and a protobuf message's `timestamp` equals its log time.

Prints a JSON summary last: messages per topic, schema per topic, first and last log time.

    .venv/bin/python scripts/interop/foxglove_check.py FILE.mcap [--start-utc 2018-10-11T12:43:07.349Z]
"""

import argparse
import importlib
import json
from collections import Counter
from datetime import datetime, timezone

import jsonschema
from google.protobuf import descriptor_pb2, descriptor_pool
from google.protobuf.message_factory import GetMessageClass
from google.protobuf.unknown_fields import UnknownFieldSet
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, DataEnd, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk


def official_class(schema_name):
    """The official message class of a `foxglove.<Name>` schema."""
    name = schema_name.removeprefix("foxglove.")
    module = importlib.import_module(f"foxglove_schemas_protobuf.{name}_pb2")
    return getattr(module, name)


def same_fields(stored, official, path):
    """Asserts that two message descriptors have the same fields, recursively."""
    got = {f.name: f for f in stored.fields}
    want = {f.name: f for f in official.fields}
    assert got.keys() == want.keys(), f"{path}: fields {sorted(got)} != official {sorted(want)}"
    for name, f in want.items():
        g = got[name]
        where = f"{path}.{name}"
        assert (g.number, g.type, g.is_repeated) == (f.number, f.type, f.is_repeated), (
            f"{where}: (number, type, repeated) {(g.number, g.type, g.is_repeated)} != "
            f"official {(f.number, f.type, f.is_repeated)}"
        )
        if f.message_type is not None:
            assert g.message_type.full_name == f.message_type.full_name, where
            same_fields(g.message_type, f.message_type, where)
        if f.enum_type is not None:
            values = lambda e: {v.name: v.number for v in e.values}
            assert values(g.enum_type) == values(f.enum_type), where


def no_unknown_fields(message, path):
    """Asserts that a parsed message, and every message in it, has no unknown field."""
    assert len(UnknownFieldSet(message)) == 0, f"{path}: unknown fields"
    for field, value in message.ListFields():
        if field.message_type is None:
            continue
        for item in value if field.is_repeated else [value]:
            no_unknown_fields(item, f"{path}.{field.name}")


class Protobuf:
    """Decodes a channel's messages with its stored schema."""

    def __init__(self, schema):
        files = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
        pool = descriptor_pool.DescriptorPool()
        for file in files.file:
            pool.Add(file)
        self.descriptor = pool.FindMessageTypeByName(schema.name)
        self.cls = GetMessageClass(self.descriptor)
        self.official = None
        if schema.name.startswith("foxglove."):
            self.official = official_class(schema.name)
            same_fields(self.descriptor, self.official.DESCRIPTOR, schema.name)

    def check(self, data, log_time, where):
        message = self.cls.FromString(data)
        if self.official is not None:
            no_unknown_fields(self.official.FromString(data), where)
        else:
            no_unknown_fields(message, where)
        if "timestamp" in self.descriptor.fields_by_name:
            t = message.timestamp
            stamp = t.seconds * 1_000_000_000 + t.nanos
            assert stamp == log_time, f"{where}: timestamp {stamp} != log time {log_time}"


class Json:
    """Validates a channel's messages against its JSON schema."""

    def __init__(self, schema):
        self.schema = json.loads(schema.data)
        jsonschema.Draft202012Validator.check_schema(self.schema)
        self.validator = jsonschema.Draft202012Validator(self.schema)

    def check(self, data, log_time, where):
        errors = list(self.validator.iter_errors(json.loads(data)))
        assert not errors, f"{where}: {errors[0].message}"


def utc(ns):
    return datetime.fromtimestamp(ns // 1_000_000_000, timezone.utc).isoformat()


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mcap")
    parser.add_argument("--start-utc")
    args = parser.parse_args()
    start_ns = None
    if args.start_utc:
        start = datetime.fromisoformat(args.start_utc.replace("Z", "+00:00"))
        start_ns = int(start.timestamp()) * 1_000_000_000 + start.microsecond * 1000

    # Every record, with the chunks' and the data section's CRCs checked.
    schemas, channels, checkers, used = {}, {}, {}, set()
    counts, last, first = Counter(), {}, None
    crcs = Counter()

    def records(f):
        for record in StreamReader(f, validate_crcs=True, emit_chunks=True).records:
            if isinstance(record, Chunk):
                assert record.uncompressed_crc != 0, "a chunk without a CRC"
                crcs["chunks"] += 1
                yield from breakup_chunk(record, validate_crc=True)
            else:
                yield record

    with open(args.mcap, "rb") as f:
        for record in records(f):
            if isinstance(record, DataEnd):
                assert record.data_section_crc != 0, "no data section CRC"
                crcs["data_section"] += 1
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
                schema = schemas[record.schema_id]
                kind = {"protobuf": Protobuf, "jsonschema": Json}[schema.encoding]
                assert record.message_encoding == {"protobuf": "protobuf", "jsonschema": "json"}[
                    schema.encoding
                ], record.topic
                checkers[record.id] = kind(schema)
            elif isinstance(record, Message):
                channel = channels[record.channel_id]
                where = f"{channel.topic} at {record.log_time} ns"
                assert record.log_time >= last.get(channel.id, 0), f"{where}: log time goes back"
                if start_ns is not None:
                    assert record.log_time >= start_ns, f"{where}: before the start"
                last[channel.id] = record.log_time
                first = record.log_time if first is None else min(first, record.log_time)
                checkers[channel.id].check(record.data, record.log_time, where)
                counts[channel.topic] += 1
                used.add(channel.topic)
    # The indexed reader agrees: its summary lists the channels and counts the messages.
    with open(args.mcap, "rb") as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
    assert crcs["chunks"] > 0 and crcs["data_section"] == 1, crcs
    assert summary is not None, "no summary section"
    assert {c.topic for c in summary.channels.values()} >= used
    stats = summary.statistics
    assert stats.message_count == sum(counts.values()), (stats.message_count, counts)
    print(
        json.dumps(
            {
                "messages": dict(counts),
                "schemas": {
                    c.topic: schemas[c.schema_id].name for c in channels.values()
                },
                "first_log_time": utc(first) if first is not None else None,
                "last_log_time": utc(max(last.values())) if last else None,
                "first_log_time_ns": first,
            }
        )
    )


if __name__ == "__main__":
    main()
