"""rosidl's own type hashes, the oracle the recorder's typestore is tested against."""
from __future__ import annotations

import json

from boom_roll_recorder.errors import TypeNotFoundError
from boom_roll_recorder.typestore import interface_file, normalize_msgtype


def installed_type_hash(msgtype: str) -> str:
    """The RIHS01 hash rosidl generated for `msgtype` (``type_hashes`` of its ``.json``)."""
    msgtype = normalize_msgtype(msgtype)
    path = interface_file(msgtype, '.json')
    try:
        hashes = json.loads(path.read_text(encoding='utf-8'))['type_hashes']
        return next(str(x['hash_string']) for x in hashes if x['type_name'] == msgtype)
    except (OSError, ValueError, KeyError, TypeError, StopIteration) as err:
        raise TypeNotFoundError(f'{path}: no type_hashes entry for {msgtype!r} ({err!r})') from None
