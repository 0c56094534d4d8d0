"""Opens a tact log.mcap with the `mcap` package (Foxglove's Python reader), independently
of tact's own reader, and prints what a user's script would find, as one JSON object:
channels (topic, schema name, schema encoding, message encoding), messages per topic,
attachments, the header metadata's row count, the first /tf message's first transform
and the /tact/time values in order."""

import json
import sys

from mcap.reader import make_reader
from mcap.stream_reader import StreamReader


def main(path):
    channels = {}
    counts = {}
    times = []
    first_tf = None
    attachments = []
    header = None
    # The stream reader reads a file cut short (a killed run) up to its last whole record,
    # where the seeking reader wants the summary at the end.
    with open(path, "rb") as f:
        schemas = {}
        try:
            for record in StreamReader(f, skip_magic=False).records:
                kind = type(record).__name__
                if kind == "Schema":
                    schemas[record.id] = record
                elif kind == "Channel":
                    s = schemas.get(record.schema_id)
                    channels[record.id] = {
                        "topic": record.topic,
                        "schema": s.name if s else "",
                        "schema_encoding": s.encoding if s else "",
                        "message_encoding": record.message_encoding,
                    }
                elif kind == "Message":
                    topic = channels[record.channel_id]["topic"]
                    counts[topic] = counts.get(topic, 0) + 1
                    if topic == "/tact/time":
                        times.append(json.loads(record.data)["t"])
                    elif topic == "/tf" and first_tf is None:
                        first_tf = json.loads(record.data)["transforms"][0]
                elif kind == "Attachment":
                    attachments.append(record.name)
                elif kind == "Metadata" and record.name == "tact-header":
                    header = json.loads(record.metadata["json"])
        except Exception as e:  # the end of a truncated file
            truncated = f"{type(e).__name__}: {e}"
        else:
            truncated = None
    # A finished file also opens with the seeking reader, through its summary.
    summary_topics = None
    if truncated is None:
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
            summary_topics = sorted(c.topic for c in summary.channels.values())
    print(
        json.dumps(
            {
                "channels": sorted(channels.values(), key=lambda c: c["topic"]),
                "counts": counts,
                "attachments": attachments,
                "rows": header.get("rows") if header else None,
                "complete": header.get("complete") if header else None,
                "first_tf": first_tf,
                "times": times,
                "truncated": truncated,
                "summary_topics": summary_topics,
            }
        )
    )


if __name__ == "__main__":
    main(sys.argv[1])
