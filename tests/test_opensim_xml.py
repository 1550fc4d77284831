"""Reading OpenSim XML (symmuscle.opensim_io.xml): every construct OpenSim 4.6
files use parses, and hostile input is refused within bounds.

The files are small synthetic ones that reproduce what the public
opensim-models files contain (tools/check_osim_files.py runs the importer on
a whole directory of them); OpenSim 4.6 itself reads an empty property as its
default (checked with Model() on such files), which is what the importer does.
"""

import sys
import xml.etree.ElementTree as ET

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symmuscle.opensim_io import OPENSIM_DEFAULTS, read_osim_muscles
from symmuscle.opensim_io import xml as osim_xml
from symmuscle.opensim_io.xml import XmlReadError, parse_xml, parse_xml_bytes

PATH = """<GeometryPath name="geometrypath"><PathPointSet><objects>
  <PathPoint name="origin"><socket_parent_frame>/ground</socket_parent_frame>
    <location>0 0 0</location></PathPoint>
  <PathPoint name="insertion"><socket_parent_frame>/bodyset/b</socket_parent_frame>
    <location>0.3 0 0</location></PathPoint></objects></PathPointSet></GeometryPath>"""

CONTACT = """<HuntCrossleyForce name="foot_contact_force">
  <appliesForce>true</appliesForce>
  <HuntCrossleyForce::ContactParametersSet name="contact_parameters"><objects>
    <HuntCrossleyForce::ContactParameters>
      <geometry>platform heel</geometry><stiffness>100000000</stiffness>
    </HuntCrossleyForce::ContactParameters>
  </objects><groups /></HuntCrossleyForce::ContactParametersSet>
</HuntCrossleyForce>"""


def model_text(forces: str) -> str:
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n'
            '<OpenSimDocument Version="40000"><Model name="m">'
            f'<ForceSet name="forceset"><objects>{forces}</objects></ForceSet>'
            '</Model></OpenSimDocument>')


def write(tmp_path, text, name="model.osim", encoding="utf-8"):
    path = tmp_path / name
    path.write_bytes(text.encode(encoding))
    return path


def muscle(cls, properties="", name="mus"):
    return f'<{cls} name="{name}">{PATH}{properties}</{cls}>'


# ---------------------------------------------------------------------------
# What OpenSim files contain
# ---------------------------------------------------------------------------

def test_element_names_with_double_colons_parse_verbatim(tmp_path):
    path = write(tmp_path, model_text(CONTACT + muscle("Thelen2003Muscle")))
    root = parse_xml(path)
    contact = root.find("Model/ForceSet/objects/HuntCrossleyForce")
    # ElementTree's find() paths cannot name such tags (it takes "a:" for a
    # namespace prefix); children are matched by tag instead
    (parameter_set,) = [c for c in contact if c.tag == "HuntCrossleyForce::ContactParametersSet"]
    (parameters,) = parameter_set.find("objects")
    assert parameters.tag == "HuntCrossleyForce::ContactParameters"
    assert parameters.find("stiffness").text == "100000000"
    (read,) = read_osim_muscles(path)
    assert read.name == "mus"


def test_the_standard_library_parser_rejects_such_names(tmp_path):
    """The reason for the module: ElementTree is namespace-aware."""
    path = write(tmp_path, model_text(CONTACT))
    with pytest.raises(ET.ParseError):
        ET.parse(path)


def test_empty_properties_take_opensims_defaults(tmp_path):
    properties = ("<max_isometric_force></max_isometric_force><fiber_damping>  </fiber_damping>"
                  "<optimal_fiber_length/><tendon_slack_length>0.25</tendon_slack_length>")
    path = write(tmp_path, model_text(muscle("Millard2012EquilibriumMuscle", properties)))
    (read,) = read_osim_muscles(path)
    defaults = OPENSIM_DEFAULTS["Millard2012EquilibriumMuscle"]
    assert read.opensim_properties["max_isometric_force"] == defaults["max_isometric_force"]
    assert read.opensim_properties["fiber_damping"] == defaults["fiber_damping"] == 0.1
    assert read.opensim_properties["optimal_fiber_length"] == 0.1
    assert read.opensim_properties["tendon_slack_length"] == 0.25
    assert {"max_isometric_force", "fiber_damping", "optimal_fiber_length"} <= set(
        read.defaulted)
    assert "tendon_slack_length" not in read.defaulted
    assert read.material.max_iso_force == 1000.0


def test_empty_millard_curve_properties_read_as_unset(tmp_path, recwarn):
    """As in Tug_of_War_Millard: optional curve properties written empty."""
    curves = ("<FiberForceLengthCurve><strain_at_zero_force>0</strain_at_zero_force>"
              "<stiffness_at_one_norm_force></stiffness_at_one_norm_force>"
              "<curviness></curviness></FiberForceLengthCurve>"
              "<TendonForceLengthCurve><stiffness_at_one_norm_force/>"
              "<norm_force_at_toe_end></norm_force_at_toe_end></TendonForceLengthCurve>")
    path = write(tmp_path, model_text(muscle("Millard2012EquilibriumMuscle", curves)))
    (read,) = read_osim_muscles(path)
    for name in ("stiffness_at_one_norm_force", "curviness", "norm_force_at_toe_end"):
        assert not [w for w in recwarn if name in str(w.message)]
        assert not [k for k in read.ignored if name in k]


def test_empty_as_absent_drops_only_empty_properties(tmp_path):
    text = ('<Model name="m"><a></a><b>  </b><c x="1"/><d>0</d><e><f/></e>'
            '<objects><Item/><Item></Item></objects><groups /></Model>')
    root = parse_xml(write(tmp_path, text), empty_as_absent=True)
    assert [c.tag for c in root] == ["c", "d", "e", "objects"]
    assert [c.tag for c in root.find("e")] == []
    assert [c.tag for c in root.find("objects")] == ["Item", "Item"]
    kept = parse_xml(write(tmp_path, text))
    assert [c.tag for c in kept] == ["a", "b", "c", "d", "e", "objects", "groups"]


def test_garbage_in_a_property_is_still_an_error(tmp_path):
    path = write(tmp_path, model_text(muscle("Thelen2003Muscle",
                                             "<max_isometric_force>x</max_isometric_force>")))
    with pytest.raises(ValueError, match=r"<max_isometric_force> must be a number, got 'x'"):
        read_osim_muscles(path)


def test_comments_processing_instructions_cdata_and_doctype(tmp_path):
    text = ('<?xml version="1.0"?>\n<!-- written by hand -->\n<!DOCTYPE OpenSimDocument>\n'
            '<?opensim note?>\n<OpenSimDocument Version="40000"><!-- c --><Model name="m">'
            '<ForceSet name="forceset"><objects><!-- the muscle -->'
            '<Thelen2003Muscle name="mus"><!-- props -->'
            f'{PATH}<max_isometric_force><![CDATA[ 500 ]]></max_isometric_force>'
            '</Thelen2003Muscle></objects></ForceSet></Model></OpenSimDocument>')
    (read,) = read_osim_muscles(write(tmp_path, text))
    assert read.opensim_properties["max_isometric_force"] == 500.0


def test_declared_encoding_and_byte_order_mark(tmp_path):
    text = model_text(muscle("Thelen2003Muscle", "", name="biceps_\u00e9"))
    latin = text.replace('encoding="UTF-8"', 'encoding="ISO-8859-1"')
    (read,) = read_osim_muscles(write(tmp_path, latin, "latin.osim", "latin-1"))
    assert read.name == "biceps_\u00e9"
    path = tmp_path / "bom.osim"
    path.write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    (read,) = read_osim_muscles(path)
    assert read.name == "biceps_\u00e9"


def test_character_references_are_kept(tmp_path):
    text = model_text(muscle("Thelen2003Muscle", name="a&amp;b&#x41;"))
    (read,) = read_osim_muscles(write(tmp_path, text))
    assert read.name == "a&bA"


NAME_START = st.sampled_from("abcXYZ_")
NAME = st.builds(lambda a, b, c: a + b + ("::" + c if c else ""), NAME_START,
                 st.text("abz09_.-", max_size=5), st.text("abcQ_", max_size=4))
TEXT = st.text(st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")), max_size=8)


def trees(depth=3):
    leaf = st.tuples(NAME, TEXT, st.just([]))
    if depth == 0:
        return leaf
    return st.one_of(leaf, st.tuples(NAME, TEXT, st.lists(trees(depth - 1), max_size=3)))


def serialise(tree) -> str:
    def escape(text):
        return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")

    tag, text, children = tree
    return f"<{tag}>{escape(text)}{''.join(serialise(c) for c in children)}</{tag}>"


def as_tuple(element):
    return (element.tag, element.text or "", [as_tuple(c) for c in element])


def normalised(tree):
    """XML turns CR and CR LF in text into LF."""
    tag, text, children = tree
    return (tag, text.replace("\r\n", "\n").replace("\r", "\n"),
            [normalised(c) for c in children])


@settings(max_examples=150, deadline=None)
@given(trees())
def test_any_tree_of_names_with_colons_reads_back(tree):
    assert as_tuple(parse_xml_bytes(serialise(tree).encode())) == normalised(tree)


# ---------------------------------------------------------------------------
# Hostile input
# ---------------------------------------------------------------------------

BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE lolz [
 <!ENTITY lol "lol">
 <!ENTITY lol1 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
 <!ENTITY lol2 "&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;">
 <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
 <!ENTITY lol9 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
]>
<OpenSimDocument><Model name="&lol9;"/></OpenSimDocument>"""


def test_entity_expansion_is_refused(tmp_path):
    path = write(tmp_path, BILLION_LAUGHS)
    with pytest.raises(XmlReadError, match="declares the XML entity 'lol'"):
        parse_xml(path)
    with pytest.raises(ValueError, match="model.osim: declares the XML entity"):
        read_osim_muscles(path)


@pytest.mark.parametrize("declaration", [
    '<!ENTITY secret SYSTEM "file:///etc/passwd">',
    '<!ENTITY % remote SYSTEM "http://example.invalid/x.dtd"> %remote;',
    '<!ENTITY logo SYSTEM "logo.gif" NDATA gif>',
])
def test_external_and_parameter_entities_are_refused(tmp_path, declaration):
    text = (f'<?xml version="1.0"?><!DOCTYPE m [{declaration}]>'
            '<OpenSimDocument><Model name="m">&secret;</Model></OpenSimDocument>')
    with pytest.raises(XmlReadError, match="entity"):
        parse_xml(write(tmp_path, text))


def test_an_external_dtd_is_not_loaded(tmp_path):
    text = ('<?xml version="1.0"?><!DOCTYPE m SYSTEM "http://example.invalid/m.dtd">'
            '<OpenSimDocument><Model name="m"/></OpenSimDocument>')
    assert parse_xml(write(tmp_path, text)).find("Model").get("name") == "m"


def test_undeclared_entity_is_a_parse_error_with_its_position(tmp_path):
    text = '<OpenSimDocument>\n<Model name="&nope;"/></OpenSimDocument>'
    with pytest.raises(XmlReadError, match=r"not readable as XML: undefined entity: "
                                           r"line 2, column \d+"):
        parse_xml(write(tmp_path, text))


def test_deep_nesting_is_a_clear_error(tmp_path):
    depth = 20 * sys.getrecursionlimit()
    text = '<OpenSimDocument><Model name="m">' + "<a>" * depth + "</a>" * depth
    path = write(tmp_path, text + "</Model></OpenSimDocument>")
    with pytest.raises(XmlReadError, match="nested deeper than max_depth = 200"):
        read_osim_muscles(path)
    assert len(list(parse_xml(path, max_depth=depth + 2).iter("a"))) == depth


def test_nesting_limit_counts_the_root(tmp_path):
    path = write(tmp_path, "<a><b><c/></b></a>")
    assert parse_xml(path, max_depth=3).find("b/c") is not None
    with pytest.raises(XmlReadError, match="max_depth = 2"):
        parse_xml(path, max_depth=2)


def test_a_large_file_is_refused_without_reading_it_whole(tmp_path, monkeypatch):
    path = write(tmp_path, "<a>" + " " * 50_000 + "</a>")
    reads = []
    real_open = open

    class CountingFile:
        def __init__(self, name, mode):
            self.file = real_open(name, mode)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.file.close()

        def read(self, size):
            reads.append(size)
            return self.file.read(size)

    monkeypatch.setattr(osim_xml, "CHUNK_BYTES", 1000)
    monkeypatch.setattr(osim_xml, "open", CountingFile, raising=False)
    with pytest.raises(XmlReadError, match="larger than max_bytes = 5000 bytes"):
        parse_xml(path, max_bytes=5000)
    assert len(reads) == 6
    assert parse_xml(path, max_bytes=50_007).tag == "a"
    with pytest.raises(XmlReadError, match="max_bytes = 50006"):
        parse_xml_bytes(path.read_bytes(), max_bytes=50_006)


@pytest.mark.parametrize("name, value", [("max_bytes", 0), ("max_depth", -1),
                                         ("max_depth", 2.5), ("max_bytes", True)])
def test_limits_are_checked(tmp_path, name, value):
    path = write(tmp_path, "<a/>")
    with pytest.raises(ValueError, match=f"{name} must be an integer >= 1, got {value!r}"):
        parse_xml(path, **{name: value})


def test_malformed_xml_names_the_file_line_and_column(tmp_path):
    path = write(tmp_path, "<OpenSimDocument>\n  <Model name='m'>\n  </Modle>", "bad.osim")
    with pytest.raises(XmlReadError, match=r"bad.osim: not readable as XML: mismatched tag: "
                                           r"line 3, column 5"):
        parse_xml(path)


def test_a_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        parse_xml(tmp_path / "none.osim")
