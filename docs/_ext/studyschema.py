"""Render the study-file schema (:data:`geardyn.study.studyfile.SCHEMA`) into the reference.

The validator reads its key lists, required keys and defaults from the same schema, so the
reference page and the validator cannot drift. ``render_rst()`` is plain Python (the test
``tests/test_docs_schema.py`` calls it without Sphinx); the directive
``.. geardyn-study-schema::`` parses its output into the page.
"""

from __future__ import annotations

import inspect

_COLUMNS = ("Key", "Type", "Required", "Default", "Allowed", "Meaning")


def _literal(v) -> str:
    if v is None:
        return "--"
    if isinstance(v, bool):
        return "``true``" if v else "``false``"
    if isinstance(v, str):
        return f'``"{v}"``'
    if isinstance(v, dict) and not v:
        return "``{}``"
    if isinstance(v, list) and not v:
        return "``[]``"
    return f"``{v!r}``"


def _allowed(key) -> str:
    a = key.allowed_values()
    if a is None:
        return ""
    if isinstance(a, str):
        return _text(a)
    return ", ".join(_literal(x) for x in a)


def _default(key, table_name: str) -> str:
    if key.required or not key.has_default:
        return ""
    d = key.default
    if table_name == "" and key.name == "name":
        return d  # the words, not a literal
    return _literal(d)


def _text(text: str) -> str:
    """Plain words as reStructuredText: ``|`` and ``*`` are markup there."""
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*")


def _cell(text: str) -> str:
    return text.replace("\n", " ") or " "


def table_title(name: str) -> str:
    """The heading of a table's section: ``[sweep]``, or the top level."""
    return "Top level" if name == "" else f"[{name}]"


def table_label(name: str) -> str:
    """The cross-reference label of a table's section."""
    return "study-top" if name == "" else "study-" + name.replace(".", "-")


def render_table(table) -> list[str]:
    """reStructuredText lines of one table: a label, a heading, a sentence, a list-table."""
    title = table_title(table.name)
    lines = [f".. _{table_label(table.name)}:", "", title, "-" * len(title), "",
             _text(table.description), ""]
    if table.kind:
        lines += [f"The plan of a study with ``kind = \"{table.name}\"``.", ""]
    lines += [".. list-table::", "   :header-rows: 1", "   :widths: 12 14 8 12 22 32", ""]
    lines.append("   * - " + "\n     - ".join(_COLUMNS))
    for k in table.keys:
        row = [f"``{k.name}``", _text(k.type), "yes" if k.required else "",
               _default(k, table.name), _allowed(k), _text(k.description)]
        lines.append("   * - " + "\n     - ".join(_cell(c) for c in row))
    lines.append("")
    return lines


def _builder_keys() -> list[str]:
    """The keys of ``system.dimensionless`` and ``system.physical`` (checked by the
    builders themselves: their parameters are the reference)."""
    from geardyn.model import DIMENSIONLESS_PARAMETERS, GearRotorSystem

    sig = inspect.signature(GearRotorSystem.from_physical)
    phys = [p for p, v in sig.parameters.items() if v.kind is v.KEYWORD_ONLY]
    return [
        ".. _study-system-builders:", "",
        "Keys of system.dimensionless and system.physical", "-" * 48, "",
        "These two tables are keyword arguments of "
        ":meth:`~geardyn.GearRotorSystem.from_dimensionless` and "
        ":meth:`~geardyn.GearRotorSystem.from_physical`, which check them (an unknown key is "
        "refused with the list of allowed ones).", "",
        "``dimensionless``: " + ", ".join(f"``{p}``" for p in DIMENSIONLESS_PARAMETERS)
        + ", and ``bearing``, ``mesh``, ``clamp``, ``phi_h``, ``phi_T``, ``name``.", "",
        "``physical`` (SI units): " + ", ".join(f"``{p}``" for p in phys) + ".", "",
    ]


def _parameters() -> list[str]:
    from geardyn.study import params as P

    return [
        ".. _study-parameters:", "", "Parameters a study can vary", "-" * 27, "",
        "The values of ``parameter`` and the keys of ``fixed``: "
        + ", ".join(f"``{p}``" for p in P.allowed_parameters()) + ". Derived names:", "",
        *(f"- ``{k}``: {d}" for k, (_, d) in P.DERIVED.items()), "",
    ]


def render_rst(schema=None) -> str:
    """The whole reference (reStructuredText): every table of ``schema`` in order, then the
    builder keys and the parameters a study can vary."""
    if schema is None:
        from geardyn.study.studyfile import SCHEMA as schema
    lines: list[str] = []
    for table in schema.values():
        lines += render_table(table)
    lines += _builder_keys() + _parameters()
    return "\n".join(lines) + "\n"


def setup(app):
    from docutils.parsers.rst import Directive
    from docutils.statemachine import StringList
    from sphinx.util.nodes import nested_parse_with_titles

    class StudySchema(Directive):
        """``.. geardyn-study-schema::``: the study-file reference, from the schema."""

        has_content = False

        def run(self):
            from docutils import nodes

            node = nodes.section()
            node.document = self.state.document
            text = StringList(render_rst().splitlines(), source="geardyn.study.studyfile.SCHEMA")
            nested_parse_with_titles(self.state, text, node)
            return node.children

    app.add_directive("geardyn-study-schema", StudySchema)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
