"""Writes the Python API page of the docs site from the docstrings of the built package.

    PYTHONPATH=build/python /usr/bin/python3 cmake/docs/python_api.py OUT.md

Standard library only (inspect), so that it runs with Debian's python3 and nothing from pip.
It documents what each module's __all__ exports (without one, its own public functions and
classes and its constants with a `#:` comment). A name in __all__ that the module lacks, or a
public function or class without a docstring, is an error (exit 1): the page would silently
miss it otherwise. Methods without a docstring are listed by signature alone.
"""

import dataclasses
import inspect
import re
import sys

# what the page must hold whatever __all__ says: the API the README and python.md teach
REQUIRED = {"vrl": ["make", "Env", "learn", "Model", "load_run", "load_study", "Run", "Study"],
            "vrl_bridge": ["Bridge", "Handler", "load_messages"]}

errors = []


def doc(obj, where):
    text = inspect.getdoc(obj)
    if not text:
        errors.append(f"{where}: no docstring")
        return ""
    return text


def default_text(v):
    """A default as the source would write it, not as an object's <...> repr."""
    if v is sys.stdout:
        return "sys.stdout"
    if inspect.isclass(v):
        return f"{v.__module__.split('.')[0]}.{v.__qualname__}".replace("numpy.", "np.")
    return repr(v)


def signature(name, obj, drop_first=False):
    """name(params) without annotations (the text says what each is), `self`/`cls` left out."""
    try:
        params = list(inspect.signature(obj).parameters.values())
    except (TypeError, ValueError):  # a builtin without a text signature
        return name
    if drop_first and params:
        params = params[1:]
    # a dataclass field's default_factory shows as <factory>: name the call instead
    factories = {f.name: f"{f.default_factory.__name__}()" for f in dataclasses.fields(obj)
                 if f.default_factory is not dataclasses.MISSING} if dataclasses.is_dataclass(obj) else {}
    parts, star = [], False
    for p in params:
        if p.kind == p.KEYWORD_ONLY and not star:
            parts.append("*")
            star = True
        text = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "") + p.name
        if p.kind == p.VAR_POSITIONAL:
            star = True
        if p.name in factories:
            text += "=" + factories[p.name]
        elif p.default is not p.empty:
            text += "=" + default_text(p.default)
        parts.append(text)
    return f"{name}({', '.join(parts)})"


def constant_comments(module):
    """`#: text` comments above `NAME = ...` in the module's source: how a constant is documented."""
    out = {}
    try:
        lines = inspect.getsource(module).splitlines()
    except (OSError, TypeError):
        return out
    for i, line in enumerate(lines):
        m = re.match(r"([A-Za-z_][A-Za-z0-9_]*)\s*(?::[^=]*)?=", line)
        if m and i > 0 and lines[i - 1].startswith("#:"):
            out[m.group(1)] = lines[i - 1][2:].strip()
    return out


def field_comments(cls):
    """`name: type  # text` lines of a dataclass's body: its fields' documentation."""
    out = {}
    try:
        src = inspect.getsource(cls)
    except (OSError, TypeError):
        return out
    for m in re.finditer(r"^\s+([a-z_][a-z0-9_]*)\s*:\s*([^=#\n]+?)\s*(?:=[^#\n]*)?#\s*(.+)$", src, re.M):
        out[m.group(1)] = (m.group(2).strip(), m.group(3).strip())
    return out


def members(cls):
    """The class's own public methods and properties, in source order."""
    own = []
    for name, value in cls.__dict__.items():
        if name.startswith("_"):
            continue
        if isinstance(value, property):
            own.append((name, "property", value.fget))
        elif isinstance(value, (classmethod, staticmethod)):
            own.append((name, type(value).__name__, value.__func__))
        elif inspect.isfunction(value):
            own.append((name, "method", value))
    return own


def document(modname, module, out):
    consts = constant_comments(module)
    exported = getattr(module, "__all__", None)
    if exported is None:  # the module's own public functions and classes, and its `#:` constants
        exported = [n for n, v in vars(module).items() if not n.startswith("_") and
                    ((inspect.isclass(v) or inspect.isfunction(v)) and v.__module__ == module.__name__
                     or n in consts)]
    for name in REQUIRED.get(modname, []):
        if name not in exported:
            errors.append(f"{modname}.{name}: not exported")
    out.append(f"## `{modname}`\n")
    out.append(doc(module, modname) + "\n")
    for name in exported:
        if not hasattr(module, name):
            errors.append(f"{modname}.{name}: in __all__ but not defined")
            continue
        obj = getattr(module, name)
        qual = f"{modname}.{name}"
        if inspect.isclass(obj):
            out.append(f"### `{qual}`\n")
            out.append(f"```python\nclass {signature(qual, obj)}\n```\n")
            out.append(doc(obj, qual) + "\n")
            if dataclasses.is_dataclass(obj):
                notes = field_comments(obj)
                rows = ["| field | type | what |", "|---|---|---|"]
                for f in dataclasses.fields(obj):
                    typ, what = notes.get(f.name, (getattr(f.type, "__name__", str(f.type)), ""))
                    rows.append(f"| `{f.name}` | `{typ}` | {what} |")
                out.append("\n".join(rows) + "\n")
            for mname, kind, fn in members(obj):
                shown = f"{name}.{mname}" if kind == "property" else signature(
                    f"{name}.{mname}", fn, drop_first=kind != "staticmethod")
                label = {"property": " (property)", "classmethod": " (class method)",
                         "staticmethod": " (static method)"}.get(kind, "")
                out.append(f"- `{shown}`{label}" + (": " + inspect.getdoc(fn).replace("\n", " ")
                                                    if inspect.getdoc(fn) else ""))
            out.append("")
        elif callable(obj):
            out.append(f"### `{qual}`\n")
            out.append(f"```python\n{signature(qual, obj)}\n```\n")
            out.append(doc(obj, qual) + "\n")
        elif inspect.ismodule(obj):
            out.append(f"### `{qual}`\n")
            out.append(f"The module `{obj.__name__}`" + (f": {consts[name]}" if name in consts else
                                                         (": " + inspect.getdoc(obj).split("\n\n")[0]
                                                          if inspect.getdoc(obj) else "")) + "\n")
        else:
            out.append(f"### `{qual}`\n")
            out.append(f"(`{type(obj).__name__}`) " + consts.get(name, "") + "\n")
            if name not in consts:
                errors.append(f"{qual}: a constant without a `#:` comment")


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: python_api.py OUT.md")
    import vrl
    import vrl_bridge
    import vrl.bridge
    out = ["# Python API\n",
           "Written from the docstrings of the built package by `cmake/docs/python_api.py` when the "
           "site is built; [python.md](../python.md) is the guide.\n"]
    document("vrl", vrl, out)
    if vrl.bridge.Bridge is not vrl_bridge.Bridge:
        errors.append("vrl.bridge is not vrl_bridge")
    out.append("`vrl.bridge` is the same module as `vrl_bridge` below, which a bridge machine "
               "imports without vrl's C++ core.\n")
    document("vrl_bridge", vrl_bridge, out)
    if errors:
        for e in errors:
            print(f"python_api.py: error: {e}", file=sys.stderr)
        sys.exit(1)
    with open(sys.argv[1], "w", encoding="utf-8") as f:
        f.write("\n".join(out).rstrip() + "\n")


if __name__ == "__main__":
    main()
