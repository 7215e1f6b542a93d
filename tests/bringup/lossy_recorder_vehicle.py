"""`vehicle` whose recorder loses messages on purpose: the bag writer takes the first DROP
messages of TOPIC and never writes them (arguments: TOPIC DROP, then vehicle's own). A fault
injected at a seam, for the end-of-replay accounting, not a timing race."""
from __future__ import annotations

import sys
from typing import Any


def main() -> int:
    from boom_roll_bringup.vehicle import main as vehicle
    from boom_roll_recorder.background import BackgroundWriter

    topic, drop = sys.argv[1], int(sys.argv[2])
    add_topic, write = BackgroundWriter.add_topic, BackgroundWriter.write
    lossy: set[int] = set()
    dropped = [0]

    def add(self: BackgroundWriter, name: str, definition: Any, qos: Any = ()) -> int:
        topic_id = add_topic(self, name, definition, qos)
        if name == topic:
            lossy.add(topic_id)
        return topic_id

    def lose(self: BackgroundWriter, topic_id: int, timestamp_ns: int, data: bytes) -> bool:
        if topic_id in lossy and dropped[0] < drop:
            dropped[0] += 1
            return True  # accepted, as a writer that lost it would say
        return write(self, topic_id, timestamp_ns, data)

    BackgroundWriter.add_topic = add  # type: ignore[method-assign]
    BackgroundWriter.write = lose  # type: ignore[method-assign]
    return vehicle(sys.argv[3:])


if __name__ == '__main__':
    sys.exit(main())
