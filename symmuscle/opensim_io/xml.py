"""Bounded XML reading for OpenSim files.

OpenSim writes element names that are not namespace-well-formed
(``HuntCrossleyForce::ContactParametersSet``), which a namespace-aware parser
(``xml.etree.ElementTree``) rejects; they are legal XML 1.0 names, so
:func:`parse_xml` reads them with expat's namespace processing off and builds
a plain :class:`xml.etree.ElementTree.Element` tree (comments and processing
instructions dropped, tag names kept verbatim).  ElementTree's ``find`` paths
cannot name such tags (it reads ``a:b`` as a namespace prefix): match
children by ``element.tag`` instead.

The input is bounded whatever the local expat version does on its own:

* a document type declaration that declares entities (internal or external,
  general or parameter: "billion laughs", external entity inclusion) is
  refused before any entity is expanded; external DTDs are never loaded;
* nesting deeper than ``max_depth`` elements is an error (not a
  ``RecursionError`` later);
* a file larger than ``max_bytes`` is refused while reading, so a huge or
  endless input is never read whole.

Every failure is an :class:`XmlReadError` (a ``ValueError``) naming the source
and, for malformed XML, the line and column.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pyexpat import ExpatError, ParserCreate, errors

MAX_BYTES = 64 * 2**20           # 70 times the largest public OpenSim model (0.9 MB);
                                 # a parsed tree takes about 5 times the file size
MAX_DEPTH = 200                  # OpenSim files nest about 15 elements deep
CHUNK_BYTES = 2**20


class XmlReadError(ValueError):
    """An XML file that cannot be read: malformed, refused or too large."""


def parse_xml(source: str | os.PathLike, max_bytes: int = MAX_BYTES, max_depth: int = MAX_DEPTH,
              empty_as_absent: bool = False) -> ET.Element:
    """The root element of the XML file ``source`` (a path), read without
    namespace processing and within the bounds described in the module.

    ``max_bytes``: largest accepted file size (bytes, >= 1); ``max_depth``:
    deepest accepted element nesting (>= 1).  ``empty_as_absent``: drop
    empty properties, i.e. elements without attributes, children or
    non-blank text (``<fiber_damping></fiber_damping>``, ``<curviness/>``),
    except the items of an ``<objects>`` list: OpenSim 4.6 reads an empty
    property as its default, as if it were absent.  Raises
    :class:`XmlReadError` (a ``ValueError``) for malformed XML, entity
    declarations, too deep nesting or a too large file; ``OSError`` if the
    file cannot be opened.
    """
    _check_limit("max_bytes", max_bytes)
    _check_limit("max_depth", max_depth)
    name = os.fspath(source)
    with open(name, "rb") as stream:
        root = _parse_stream(stream, name, max_bytes, max_depth)
    return _drop_empty_properties(root) if empty_as_absent else root


def parse_xml_bytes(data: bytes, source: str = "<bytes>", max_bytes: int = MAX_BYTES,
                    max_depth: int = MAX_DEPTH, empty_as_absent: bool = False) -> ET.Element:
    """:func:`parse_xml` for a document held in memory (``source`` names it in
    error messages)."""
    _check_limit("max_bytes", max_bytes)
    _check_limit("max_depth", max_depth)
    if len(data) > max_bytes:
        raise XmlReadError(f"{source}: larger than max_bytes = {max_bytes} bytes")
    root = _Builder(source, max_depth).feed_all([bytes(data)])
    return _drop_empty_properties(root) if empty_as_absent else root


def _is_empty_property(element: ET.Element) -> bool:
    return not len(element) and not element.attrib and not (element.text or "").strip()


def _drop_empty_properties(root: ET.Element) -> ET.Element:
    stack = [root]
    while stack:
        parent = stack.pop()
        if parent.tag != "objects":
            for child in [c for c in parent if _is_empty_property(c)]:
                parent.remove(child)
        stack.extend(parent)
    return root


def _check_limit(name, value):
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")


def _parse_stream(stream, source, max_bytes, max_depth):
    def chunks():
        total = 0
        while True:
            chunk = stream.read(CHUNK_BYTES)
            if not chunk:
                return
            total += len(chunk)
            if total > max_bytes:
                raise XmlReadError(f"{source}: larger than max_bytes = {max_bytes} bytes")
            yield chunk

    return _Builder(source, max_depth).feed_all(chunks())


class _Builder:
    """An expat parser (no namespaces) feeding an ElementTree TreeBuilder."""

    def __init__(self, source, max_depth):
        self.source = source
        self.max_depth = max_depth
        self.depth = 0
        self.tree = ET.TreeBuilder()
        parser = ParserCreate()                    # no namespace_separator: names verbatim
        parser.buffer_text = True
        parser.ordered_attributes = False
        parser.StartElementHandler = self._start
        parser.EndElementHandler = self._end
        parser.CharacterDataHandler = self.tree.data
        parser.EntityDeclHandler = self._refuse_entity
        parser.UnparsedEntityDeclHandler = self._refuse_unparsed_entity
        parser.ExternalEntityRefHandler = self._refuse_external
        self.parser = parser

    def feed_all(self, chunks) -> ET.Element:
        try:
            for chunk in chunks:
                self.parser.Parse(chunk, False)
            self.parser.Parse(b"", True)
        except ExpatError as error:
            message = errors.messages.get(error.code, str(error))
            raise XmlReadError(f"{self.source}: not readable as XML: {message}: "
                               f"line {error.lineno}, column {error.offset + 1}") from None
        return self.tree.close()

    def _where(self):
        return f"line {self.parser.CurrentLineNumber}"

    def _start(self, tag, attributes):
        self.depth += 1
        if self.depth > self.max_depth:
            raise XmlReadError(f"{self.source}: elements nested deeper than max_depth = "
                               f"{self.max_depth} ({self._where()})")
        self.tree.start(tag, attributes)

    def _end(self, tag):
        self.depth -= 1
        self.tree.end(tag)

    def _refuse_entity(self, name, *args):
        raise XmlReadError(f"{self.source}: declares the XML entity {name!r} "
                           f"({self._where()}); entity declarations are refused")

    def _refuse_unparsed_entity(self, name, *args):
        self._refuse_entity(name)

    def _refuse_external(self, context, base, system_id, public_id):
        raise XmlReadError(f"{self.source}: refers to the external entity "
                           f"{system_id or public_id!r} ({self._where()}); external "
                           "entities are refused")
