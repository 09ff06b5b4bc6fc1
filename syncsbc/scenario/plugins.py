"""User protocols: resolving ``module:Class`` and entry-point names, and checking ``protocol.params``.

One resolver serves ``scenario validate``, ``run`` (through scenario validation) and ``syncsbc check``:

- a built-in name (``esb``, ``esi``, ...) is the built-in class;
- ``module:Class`` imports ``module`` as Python would, from installed packages, then from the current
  directory, then from the directories passed in (a scenario file's own directory), so
  ``syncsbc check myproto:Majority`` works from the folder holding ``myproto.py`` without PYTHONPATH;
- a name registered by an installed package in the entry-point group ``syncsbc.protocols``
  (``[project.entry-points."syncsbc.protocols"] majority = "mypkg.proto:Majority"``) stands for its target.

Importing a module runs its import-time code, as loading any Python plugin does: name only modules you
trust. Every failure (no such module, no such class, not a Protocol subclass, abstract, unknown, missing
or wrongly typed parameter) is a :class:`PluginError`, a ``ValueError`` with a one-line message.
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import sys
import typing
from importlib import metadata
from pathlib import Path
from typing import Any, Iterator, Sequence

from syncsbc.protocols.base import Protocol
from syncsbc.protocols.registry import STACKS, canonical_name

#: The entry-point group installed packages register protocols in.
ENTRY_POINT_GROUP = "syncsbc.protocols"


#: Most values (nested ones counted) ``protocol.params`` may hold.
MAX_PARAM_VALUES = 10_000


class PluginError(ValueError):
    """A protocol reference that cannot be used; the message is one line."""


def entry_points() -> dict[str, str]:
    """Installed protocols: entry-point name -> ``module:Class``."""
    try:
        found = metadata.entry_points(group=ENTRY_POINT_GROUP)
    except Exception:  # a broken distribution's metadata must not break validation
        return {}
    return {ep.name: ep.value.replace(" ", "") for ep in found}


def canonical_reference(stack: str) -> str:
    """``stack`` with an entry-point name replaced by its ``module:Class`` (other names unchanged)."""
    key = canonical_name(stack)
    if ":" in key or key in STACKS or key == "none":
        return key
    target = entry_points().get(stack.strip())
    return target if target else key


@contextlib.contextmanager
def _search_path(dirs: Sequence[Path]) -> Iterator[None]:
    extra = [str(Path(d).resolve()) for d in (Path.cwd(), *dirs)]
    added = [d for d in dict.fromkeys(extra) if d not in sys.path]
    sys.path.extend(added)
    try:
        yield
    finally:
        for d in added:
            with contextlib.suppress(ValueError):
                sys.path.remove(d)


def resolve_protocol(stack: str, search_dirs: Sequence[str | Path] = ()) -> type[Protocol]:
    """The Protocol class ``stack`` names (see the module doc); PluginError when there is none."""
    key = canonical_reference(stack)
    if ":" not in key:
        if key in STACKS:
            return STACKS[key]
        names = ", ".join([*STACKS, *entry_points()])
        raise PluginError(f"unknown protocol {stack!r}; expected one of {names} or module:Class")
    module_name, _, attr = key.partition(":")
    if not module_name or not attr or not all(p.isidentifier() for p in (*module_name.split("."), *attr.split("."))):
        raise PluginError(f"protocol reference {stack!r} must look like module:Class (Python names)")
    try:
        with _search_path([Path(d) for d in search_dirs]):
            module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        where = "installed packages, the current directory" + (" or the scenario's directory" if search_dirs else "")
        missing = exc.name or module_name
        raise PluginError(f"cannot import module {module_name!r}: no module {missing!r} in {where}") from None
    except BaseException as exc:  # the module's own import code failed; SystemExit from it too
        if isinstance(exc, KeyboardInterrupt):
            raise
        first = str(exc).splitlines()[0] if str(exc) else ""
        raise PluginError(f"importing module {module_name!r} raised {type(exc).__name__}{': ' + first if first else ''}") from None
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise PluginError(f"module {module_name!r} has no class {attr!r}")
        obj = getattr(obj, part)
    if not (isinstance(obj, type) and issubclass(obj, Protocol)):
        raise PluginError(f"{key} is not a subclass of syncsbc.protocols.base.Protocol")
    if inspect.isabstract(obj):
        missing = ", ".join(sorted(getattr(obj, "__abstractmethods__", ())))
        raise PluginError(f"{key} is abstract (it does not implement {missing})")
    return obj


def _annotations(init: Any) -> dict[str, Any]:
    try:
        return typing.get_type_hints(init)
    except Exception:  # unresolvable annotations are not checked
        return {}


def _type_ok(value: Any, annotation: Any) -> bool:
    from pydantic import TypeAdapter, ValidationError

    if annotation in (int, float) and isinstance(value, bool):
        return False
    try:
        TypeAdapter(annotation).validate_python(value, strict=True)
    except ValidationError:
        return False
    except Exception:  # an annotation pydantic cannot check
        return True
    return True


def check_params(cls: type[Protocol], params: dict[str, Any], n_classes: int = 3) -> None:
    """``params`` against ``cls``'s constructor: unknown key, missing required parameter, wrong type.

    Constructors that take ``**kwargs`` are also tried once (robot 0) so that the class's own checks
    speak; their TypeError or ValueError becomes a PluginError.
    """
    count, stack = 0, [params]
    while stack:  # keyword arguments are small: a huge value is a mistake or an expanded alias bomb
        node = stack.pop()
        count += 1
        if count > MAX_PARAM_VALUES:
            raise PluginError(f"params: more than {MAX_PARAM_VALUES} values in all")
        if isinstance(node, dict):
            stack.extend(node.values())
        elif isinstance(node, list):
            stack.extend(node)
    try:
        signature = inspect.signature(cls.__init__)
    except (TypeError, ValueError):
        return
    named = list(signature.parameters.values())[3:]  # self, robot_id, n_classes
    var_kw = any(p.kind is p.VAR_KEYWORD for p in named)
    accepted = {p.name: p for p in named if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    hints = _annotations(cls.__init__)
    for key in params:
        if not isinstance(key, str) or not key.isidentifier():
            raise PluginError(f"params: {key!r} is not a parameter name")
        if key not in accepted and not var_kw:
            valid = ", ".join(accepted) or "none"
            raise PluginError(f"params.{key}: unknown parameter of {cls.__qualname__} (it takes: {valid})")
    for name, p in accepted.items():
        if p.default is p.empty and name not in params:
            raise PluginError(f"params.{name}: required by {cls.__qualname__} but not given")
        if name in params and name in hints and not _type_ok(params[name], hints[name]):
            want = getattr(hints[name], "__name__", str(hints[name]))
            raise PluginError(f"params.{name}: expected {want}, got {type(params[name]).__name__} {params[name]!r:.40}")
    if var_kw:
        try:
            cls(0, n_classes, **params)
        except (TypeError, ValueError) as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise PluginError(f"params: {cls.__qualname__} refuses them: {first}") from None
