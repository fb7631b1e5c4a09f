"""Short cross-references of the docstrings resolved to the object nearest the referring module.

The docstrings name objects the way a reader of the source does: ``:func:`identify``` in a module of
phantom_pin.identification, ``:class:`Device``` in phantom_pin.hardware. Sphinx resolves such a name only if it
is defined in the referring module itself (or its class); otherwise the build warns "target not found" (or
"more than one target" when two modules define the name, e.g. phantom_pin.device.Device and
phantom_pin.identification.synthetic.Device). This extension applies one rule to both cases:

- a name matches every documented object whose qualified name is that name or ends with ``.`` + that name, of a
  type the role accepts (``:func:`` a function or method, ``:class:`` a class or exception, ...);
- among the matches, the ones whose module shares the longest dotted prefix with the referring module win;
- exactly one winner resolves the reference;
- otherwise Python decides: the name is looked up the way the referring module's code sees it (an attribute of that
  module, of its class, or a dotted path from the top), and links to where the object is documented (its defining
  module and qualified name: ``phantom_pin.load`` is phantom_pin.model.load), or, for a constant or a private
  helper that has no entry of its own, to the page of the module that holds it; a TypeVar is plain text;
- a name Python cannot resolve either leaves Sphinx's warning (the build fails under -W), so a wrong name in a
  docstring is still caught, not linked to a guess.
"""

from __future__ import annotations

import importlib
import inspect
import re
import typing

from sphinx.domains.python import PythonDomain
from sphinx.util.nodes import make_refnode


def _shared_prefix(a: str, b: str) -> int:
    n = 0
    for x, y in zip(a.split("."), b.split(".")):
        if x != y:
            break
        n += 1
    return n


def _nearest(names: list[str], modname: str | None) -> list[str]:
    """The names whose module shares the longest dotted prefix with ``modname`` (all of them if it is None)."""
    if not modname or len(names) < 2:
        return names
    score = {name: _shared_prefix(name, modname) for name in names}
    best = max(score.values())
    return [name for name in names if score[name] == best]


def _candidates(domain: PythonDomain, target: str, role: str) -> list[str]:
    types = set(domain.objtypes_for_role(role) or ())
    if role == "obj":
        types = set(domain.object_types)
    suffix = "." + target
    return [name for name, entry in domain.objects.items()
            if (name == target or name.endswith(suffix)) and entry.objtype in types and not entry.aliased]


_MISSING = object()


def _import(name: str):
    try:
        return importlib.import_module(name)
    except Exception:  # noqa: BLE001 - not a module (or not importable here): not a resolution
        return None


def _chain(obj, parts: list[str]):
    """``(owner, value)`` of ``obj.a.b...`` (owner: the last object before the value), or ``(None, _MISSING)``.

    A dataclass field, an annotated attribute without a class-level value or an instance attribute the class's
    code assigns (``self.name = ...``) counts, with value ``_MISSING`` and its class as the owner."""
    owner = None
    for i, part in enumerate(parts):
        owner, value = obj, getattr(obj, part, _MISSING)
        if value is _MISSING:
            declared = (part in getattr(obj, "__annotations__", {}) or part in getattr(obj, "__dataclass_fields__", {})
                        or _assigned(obj, part))
            if i == len(parts) - 1 and isinstance(obj, type) and declared:
                return owner, _MISSING
            return None, _MISSING
        obj = value
    return owner, obj


def _assigned(cls, name: str) -> bool:
    if not isinstance(cls, type):
        return False
    try:
        source = inspect.getsource(cls)
    except (OSError, TypeError):
        return False
    return re.search(rf"\bself\.{re.escape(name)}\s*(?::[^=]+)?=(?!=)", source) is not None


def _python_lookup(target: str, modname: str | None, classname: str | None):
    """``(owner, value)`` that ``target`` names as seen from ``modname`` (and its class), or None."""
    parts = target.split(".")
    starts = []
    if modname and (module := _import(modname)) is not None:
        if classname:
            cls_owner, cls = _chain(module, classname.split("."))
            if cls_owner is not None and cls is not _MISSING:
                starts.append(cls)
        starts.append(module)
    for start in starts:
        owner, value = _chain(start, parts)
        if owner is not None:
            return owner, value
    for i in range(len(parts) - 1, 0, -1):  # a dotted path from the top: the longest importable module prefix
        if (module := _import(".".join(parts[:i]))) is not None:
            owner, value = _chain(module, parts[i:])
            return (owner, value) if owner is not None else None
    return None


def _canonical(obj) -> str | None:
    if isinstance(obj, type(typing)):
        return obj.__name__
    module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if isinstance(module, str) and isinstance(qualname, str) and "<" not in qualname:
        return f"{module}.{qualname}"
    return None


def _owner_name(owner) -> str | None:
    return owner.__name__ if isinstance(owner, type(typing)) else _canonical(owner)


def _python_target(domain: PythonDomain, target: str, modname: str | None, classname: str | None):
    """The documented name ``target`` resolves to in Python (or its holder's), ``""`` for plain text, or None."""
    found = _python_lookup(target, modname, classname)
    if found is None:
        return None
    owner, value = found
    if isinstance(value, typing.TypeVar):
        return ""
    name = _canonical(value) if value is not _MISSING else None
    if name in domain.objects:
        return name
    holder = _owner_name(owner)
    if holder in domain.objects:  # an attribute, constant or helper without its own entry: its holder's
        member = f"{holder}.{target.split('.')[-1]}"
        return member if member in domain.objects else holder
    return None


def _missing_reference(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    domain: PythonDomain = env.get_domain("py")
    target = node["reftarget"].lstrip(".~")
    names = _nearest(_candidates(domain, target, node["reftype"]), node.get("py:module"))
    if len(names) == 1:
        name = names[0]
    else:
        name = _python_target(domain, target, node.get("py:module"), node.get("py:class"))
        if name is None:
            return None
        if name == "":
            return contnode
    entry = domain.objects[name]
    return make_refnode(app.builder, node.get("refdoc", ""), entry.docname, entry.node_id, contnode, name)


_find_obj = PythonDomain.find_obj


def _find_obj_nearest(self, env, modname, classname, name, type, searchmode=0):
    matches = _find_obj(self, env, modname, classname, name, type, searchmode)
    if len(matches) > 1 and modname:
        found = _python_lookup(name, modname, classname)
        canonical = _canonical(found[1]) if found is not None and found[1] is not _MISSING else None
        if canonical in {m[0] for m in matches}:
            return [m for m in matches if m[0] == canonical]
        keep = set(_nearest([m[0] for m in matches], modname))
        matches = [m for m in matches if m[0] in keep]
    return matches


def setup(app):
    PythonDomain.find_obj = _find_obj_nearest  # "more than one target": the nearest module's, if it is one
    app.connect("missing-reference", _missing_reference)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

