"""Metadata values typed as what they spell.

plunge writes every metadata value as text: numbers in shortest round-trip form (`0.001`,
`1e-5`, `inf`), flags as `true`/`false`, lists as JSON (`[0.0,-9.81]`). `typed` turns them
back into Python values; hashes, paths, names and versions stay text.
"""

import json
import re
from typing import Dict, Union

Value = Union[bool, int, float, list, dict, str]

_INTEGER = re.compile(r"-?[0-9]+")
#: Keys whose values are text even when they look like numbers (a hash of digits only, a
#: file called `1`).
_TEXT_KEY = re.compile(r"(sha256|_file|_version|^kind|^name|^preset|_choice|^library|^error)$")


def typed(key: str, text: str) -> Value:
    """The value of metadata `key` written as `text`, as the number, flag or list it spells."""
    if _TEXT_KEY.search(key):
        return text
    if text in ("true", "false"):
        return text == "true"
    if _INTEGER.fullmatch(text):
        return int(text)
    try:
        return float(text)
    except ValueError:
        pass
    if text[:1] in ("[", "{"):
        try:
            return json.loads(text)
        except ValueError:
            return text
    return text


def typed_records(records: Dict[str, Dict[str, str]]) -> Dict[str, Dict[str, Value]]:
    """Every record's values through `typed`."""
    return {name: {key: typed(key, text) for key, text in record.items()} for name, record in records.items()}
