"""A lock-step driver's check that its graph is its own.

Two graphs in one ROS domain mix silently: each controller takes the other sim's samples,
/clock jumps between two time lines, each driver takes the other controller's status as
its answer. A lock-step graph has exactly one /clock publisher (the driver) and at most one
controller (one /controller/status and one /damper/command publisher); any more is a
foreign participant and the run is refused (LockstepConflict) rather than its numbers.
Counts, not names: two benches both have nodes called `sim` and `controller`.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

# topic (relative names resolve in the driver's namespace, as its own) -> the most
# publishers one lock-step graph has on it
OWN_PUBLISHERS: Mapping[str, int] = {'/clock': 1, 'controller/status': 1, 'damper/command': 1}


class LockstepConflict(RuntimeError):
    """Another graph publishes on this lock-step graph's topics; the message lists them."""


def foreign_publishers(node: Any, limits: Mapping[str, int] = OWN_PUBLISHERS) -> str | None:
    """What breaks `limits` on `node`'s graph ('/clock: 2 publishers (sim, sim), at most 1'),
    or None when the graph is only ours. `node`: an rclpy Node."""
    found = []
    for name, most in limits.items():
        topic = node.resolve_topic_name(name)
        publishers = node.get_publishers_info_by_topic(topic)
        if len(publishers) > most:
            names = ', '.join(sorted(_node(p) for p in publishers))
            found.append(f'{topic}: {len(publishers)} publishers ({names}), at most {most}')
    return '; '.join(found) or None


def _node(endpoint: Any) -> str:
    if endpoint.node_name.startswith('_NODE_NAME_UNKNOWN'):  # discovered before its node info
        return 'a node not yet named'
    return f'{endpoint.node_namespace.rstrip("/")}/{endpoint.node_name}'


def check_own_graph(node: Any, limits: Mapping[str, int] = OWN_PUBLISHERS) -> None:
    """LockstepConflict naming the foreign publishers, if there are any."""
    found = foreign_publishers(node, limits)
    if found is not None:
        raise LockstepConflict(f'lock-step: another graph shares ROS domain '
                               f'{node.context.get_domain_id()}: {found}')
