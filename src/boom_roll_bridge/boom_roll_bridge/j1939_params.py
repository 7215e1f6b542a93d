"""The bridge's J1939 ROS parameters: the address-claim switch, the preferred source address
and the NAME fields, each a ParamSpec with its range (no rclpy here).

Their defaults are the mapping file's ``j1939:`` section (and, for the switch, whether the
command frame has a 29-bit J1939 identifier), so ``ros2 param get`` shows what the bridge
claims with and a launch file overrides one field (two bridges on one bus: their own
``j1939.identity_number``) without a second mapping file. The shipped NAME is a placeholder
(identity number and manufacturer code 0) that the bridge refuses to claim with on a real
bus: each unit sets its own (`check_identity`, docs/install.md).
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from boom_roll_bridge.errors import BridgeConfigError
from boom_roll_bridge.j1939 import NAME_LAYOUT, J1939Config, J1939Name
from boom_roll_common.param_specs import ParamSpec

PREFIX = 'j1939.'
CLAIM = PREFIX + 'address_claim'
ADDRESS = PREFIX + 'preferred_address'
AAC = 'arbitrary_address_capable'

HELP = [
    f'  {CLAIM} (default: true when the command frame has a 29-bit ID): claim a J1939-81 source '
    'address before sending; false for a bus that is not J1939',
    f'  {ADDRESS} (default: the mapping file\'s j1939 section, 0x27): 0-253',
    f'  {PREFIX}<NAME field> (default: the mapping file\'s): {AAC} (true/false), '
    + ', '.join(f'{n} (0-{(1 << w) - 1})' for n, _, w in NAME_LAYOUT if n != AAC),
    f'  {PREFIX}identity_number, {PREFIX}manufacturer_code: this unit\'s own; the shipped 0 and 0 '
    'are a placeholder the bridge refuses to claim with on a real bus (set them, see '
    'docs/install.md, or ' + CLAIM + ':=false)',
]


def j1939_parameters(config: J1939Config, j1939_bus: bool) -> tuple[ParamSpec, ...]:
    """The spec of every J1939 parameter, defaults from ``config``."""
    specs = [
        ParamSpec(CLAIM, bool, bool(j1939_bus), description=(
            'claim a J1939-81 source address (NAME and preferred address below) before the '
            'command frame goes out; default true when the command frame has a 29-bit ID; '
            'false: send from the DBC\'s ID at once'), read_only=True),
        ParamSpec(ADDRESS, int, config.preferred_address, 0, 253, description=(
            'source address claimed first; lost to a lower NAME: the next free of 128-247 '
            f'if {PREFIX}{AAC}, else Cannot Claim (nothing sent)'), read_only=True),
    ]
    name = config.name
    for field, _, width in NAME_LAYOUT:
        if field == AAC:
            specs.append(ParamSpec(PREFIX + field, bool, bool(name.arbitrary_address_capable),
                                   description='NAME bit 63: may move to another address after '
                                   'losing its own', read_only=True))
        else:
            specs.append(ParamSpec(PREFIX + field, int, int(getattr(name, field)), 0, (1 << width) - 1,
                                   description=f'NAME field {field} ({width} bit)', read_only=True))
    return tuple(specs)


def check_identity(config: J1939Config | None, interface: str) -> None:
    """Refuse to claim with the shipped placeholder NAME (manufacturer code 0, identity number
    0) on a bus the bridge opens itself, other than python-can's in-process ``virtual``: two
    units with one NAME contend for their address by accident. BridgeConfigError says which
    parameters to set."""
    if config is None or interface == 'virtual':
        return
    name = config.name
    if name.manufacturer_code == 0 and name.identity_number == 0:
        raise BridgeConfigError(
            f'{PREFIX}*: the J1939 NAME is the shipped placeholder (manufacturer_code 0, '
            f'identity_number 0): set {PREFIX}identity_number (unique per unit, e.g. its serial '
            f'number) and {PREFIX}manufacturer_code, or {CLAIM}:=false on a bus that is not J1939')


def j1939_config(values: Mapping[str, Any]) -> J1939Config | None:
    """The claim configuration from the parameter values; None when claiming is off."""
    if not values[CLAIM]:
        return None
    try:
        name = J1939Name(**{f: values[PREFIX + f] for f, _, _ in NAME_LAYOUT})
        return J1939Config(name, values[ADDRESS])
    except ValueError as exc:  # the ranges above should have caught it
        raise BridgeConfigError(f'parameters {PREFIX}*: {exc}') from None
