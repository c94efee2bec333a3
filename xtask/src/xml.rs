//! The one way this project writes XML: quick-xml's writer, indented by two
//! spaces, with attribute values escaped by it. The model descriptions
//! fill their fixed frame (the template) with [`fragment`]s; the SSDs are
//! whole [`document`]s.

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};

/// The writer the element functions below take.
pub(crate) type Xml = Writer<Vec<u8>>;

/// Opens `<tag a="…">`.
pub(crate) fn open(w: &mut Xml, tag: &str, attrs: &[(&str, &str)]) -> std::io::Result<()> {
    w.write_event(Event::Start(element(tag, attrs)))
}

/// Writes `<tag a="…"/>`.
pub(crate) fn empty(w: &mut Xml, tag: &str, attrs: &[(&str, &str)]) -> std::io::Result<()> {
    w.write_event(Event::Empty(element(tag, attrs)))
}

/// Closes `</tag>`.
pub(crate) fn close(w: &mut Xml, tag: &str) -> std::io::Result<()> {
    w.write_event(Event::End(BytesEnd::new(tag)))
}

/// Writes `<!-- text -->`.
pub(crate) fn comment(w: &mut Xml, text: &str) -> std::io::Result<()> {
    w.write_event(Event::Comment(BytesText::new(text)))
}

/// `<tag>` with the attributes in the order given.
pub(crate) fn element<'a>(tag: &'a str, attrs: &[(&str, &str)]) -> BytesStart<'a> {
    let mut e = BytesStart::new(tag);
    for a in attrs {
        e.push_attribute(*a);
    }
    e
}

/// The elements `f` writes, each line indented by `indent` spaces more (to
/// sit at its place in a template), without a trailing newline.
pub(crate) fn fragment(indent: usize, f: impl FnOnce(&mut Xml) -> std::io::Result<()>) -> Result<String, String> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    f(&mut w).map_err(|e| e.to_string())?;
    let text = String::from_utf8(w.into_inner()).map_err(|e| e.to_string())?;
    let pad = " ".repeat(indent);
    Ok(text.lines().map(|l| format!("{pad}{l}")).collect::<Vec<_>>().join("\n"))
}

/// A whole document: the UTF-8 declaration, the elements `f` writes, a
/// final newline.
pub(crate) fn document(f: impl FnOnce(&mut Xml) -> std::io::Result<()>) -> Result<String, String> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .map_err(|e| e.to_string())?;
    f(&mut w).map_err(|e| e.to_string())?;
    let mut text = String::from_utf8(w.into_inner()).map_err(|e| e.to_string())?;
    text.push('\n');
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attribute_values_are_escaped_and_documents_parse_back() {
        let text = document(|w| {
            open(w, "a", &[("name", "x < y & \"z\"")])?;
            empty(w, "b", &[("v", "1")])?;
            comment(w, " note ")?;
            close(w, "a")
        })
        .unwrap();
        assert!(
            text.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<a "),
            "{text}"
        );
        assert!(text.contains("x &lt; y &amp; &quot;z&quot;"), "{text}");
        assert!(text.contains("\n  <b v=\"1\"/>"), "{text}");
        // the reader gives the value back as written
        let mut r = quick_xml::Reader::from_str(&text);
        loop {
            match r.read_event().unwrap() {
                Event::Start(e) if e.try_get_attribute("name").unwrap().is_some() => {
                    let v = e.try_get_attribute("name").unwrap().unwrap();
                    let value = v.normalized_value(quick_xml::XmlVersion::Explicit1_0).unwrap();
                    assert_eq!(value, "x < y & \"z\"");
                    break;
                }
                Event::Eof => panic!("no <a>"),
                _ => {}
            }
        }
    }

    #[test]
    fn fragments_are_indented_for_their_place() {
        let text = fragment(4, |w| {
            open(w, "a", &[])?;
            empty(w, "b", &[])?;
            close(w, "a")
        })
        .unwrap();
        assert_eq!(text, "    <a>\n      <b/>\n    </a>");
    }
}
