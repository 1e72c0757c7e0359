//! XML well-formedness as expat checks it (VTK's XML reader parses with
//! expat), for what quick-xml (vtkio 0.7's tokenizer) lets through: it
//! reads an attribute list lazily and leniently, keeps control characters,
//! undefined entities and text after the root element, and takes an XML
//! declaration anywhere. Comparing with VTK 9.7.2 on 32,593 fuzzed files
//! found 26 that psi-render read and expat refused ("not well-formed
//! (invalid token)", "junk after document element", "XML or text
//! declaration not at start of entity").
//!
//! The grammar is XML 1.0's (W3C Recommendation, fifth edition), §2.2
//! `Char`, §2.3 `Name` and `S`, §2.4 `CharData`, §2.5 `Comment`, §3.1
//! `STag`/`Attribute`/`AttValue`, §4.1 `Reference`, with one
//! approximation: any non-ASCII character counts as a name character
//! (XML excludes a few, such as U+00D7); the file is UTF-8 already.
//! Entities other than the five predefined ones are undefined, as VTK
//! files have no DTD.

use super::appended_stop::AppendedStop;

/// §2.3 `S`.
fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\n')
}

fn is_name_start(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_' || b == b':' || b >= 0x80
}

fn is_name_char(b: u8) -> bool {
    is_name_start(b) || b.is_ascii_digit() || b == b'-' || b == b'.'
}

/// The first byte of a UTF-8 document that is not an XML `Char` (§2.2):
/// a control character other than tab, line feed and carriage return, or
/// the first byte of U+FFFE / U+FFFF (`EF BF BE`, `EF BF BF`).
pub(crate) fn first_non_char(xml: &[u8]) -> Option<usize> {
    let control = |b: u8| b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r');
    let bad_at = |i: usize| {
        control(xml[i])
            || (xml[i] == 0xEF
                && xml.get(i + 1) == Some(&0xBF)
                && matches!(xml.get(i + 2), Some(0xBE | 0xBF)))
    };
    // Whole blocks without an early exit, which the compiler vectorizes (a
    // byte-at-a-time search cost 0.4 s on a 372 MB file); a block with a
    // suspect byte (a control character or 0xEF) is searched exactly.
    const BLOCK: usize = 64;
    let mut start = 0;
    for block in xml.chunks(BLOCK) {
        if block
            .iter()
            .fold(false, |any, &b| any | control(b) | (b == 0xEF))
        {
            if let Some(i) = (start..start + block.len()).find(|&i| bad_at(i)) {
                return Some(i);
            }
        }
        start += block.len();
    }
    None
}

/// The length of the `Name` at the start of `s`, if one is there.
fn name(s: &[u8]) -> Option<usize> {
    if !s.first().copied().is_some_and(is_name_start) {
        return None;
    }
    Some(s.iter().position(|&b| !is_name_char(b)).unwrap_or(s.len()))
}

/// A start tag's content between `<` and `>` (without a closing `/`):
/// `Name (S Attribute)* S?`, attribute names unique (§3.1).
/// Most attributes a start tag may have. quick-xml, which vtkio reads with,
/// checks every attribute's name against every other's, and so does this
/// check: a 1 MB `.vtu` whose one start tag had 100,000 attributes took
/// 19.8 s to refuse or read (session 9). VTK writes at most 7 plus one
/// `ComponentName` per named component.
const MAX_ATTRIBUTES: usize = 256;

/// The refusal of a file expat does not read: `what` is wrong at byte
/// `byte`.
pub(crate) fn not_well_formed(what: impl std::fmt::Display, byte: usize) -> String {
    format!(
        "the XML is not well-formed: {what} (byte {byte}); VTK's parser (expat) refuses the file"
    )
}

pub(crate) fn start_tag(raw: &[u8]) -> Result<(), String> {
    let bad = |what: &str| {
        let shown: String = String::from_utf8_lossy(&raw[..raw.len().min(60)])
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect();
        Err(format!("a malformed start tag <{shown}…>: {what}"))
    };
    let Some(mut i) = name(raw) else {
        return bad("no element name");
    };
    let mut seen: Vec<&[u8]> = Vec::new();
    loop {
        let spaced = raw.get(i).copied().is_some_and(is_space);
        while raw.get(i).copied().is_some_and(is_space) {
            i += 1;
        }
        if i == raw.len() {
            return Ok(());
        }
        if !spaced {
            return bad("no white space before an attribute");
        }
        let Some(n) = name(&raw[i..]) else {
            return bad("an attribute without a name");
        };
        let key = &raw[i..i + n];
        if seen.len() == MAX_ATTRIBUTES {
            return bad(&format!(
                "more than {MAX_ATTRIBUTES} attributes (VTK's writers give a dozen or \
                 so; the XML reader vtkio uses compares each with all the others)"
            ));
        }
        if seen.contains(&key) {
            return bad(&format!(
                "attribute {} given twice",
                String::from_utf8_lossy(key)
            ));
        }
        seen.push(key);
        i += n;
        while raw.get(i).copied().is_some_and(is_space) {
            i += 1;
        }
        if raw.get(i) != Some(&b'=') {
            return bad("an attribute without '='");
        }
        i += 1;
        while raw.get(i).copied().is_some_and(is_space) {
            i += 1;
        }
        let quote = match raw.get(i) {
            Some(&q @ (b'"' | b'\'')) => q,
            _ => return bad("an attribute value without quotes"),
        };
        let value_start = i + 1;
        let Some(len) = raw[value_start..].iter().position(|&b| b == quote) else {
            return bad("an unterminated attribute value");
        };
        let value = &raw[value_start..value_start + len];
        if value.contains(&b'<') {
            return bad("'<' in an attribute value");
        }
        references(value).map_err(|e| format!("in an attribute value: {e}"))?;
        i = value_start + len + 1;
    }
}

/// Character data (§2.4): every `&` starts a reference (§4.1) and `]]>`
/// does not occur.
pub(crate) fn char_data(raw: &[u8]) -> Result<(), String> {
    // One pass for both (array data hold neither).
    for at in memchr::memchr2_iter(b'&', b']', raw) {
        if raw[at] == b']' {
            if raw[at..].starts_with(b"]]>") {
                return Err("\"]]>\" in text".into());
            }
        } else {
            reference(&raw[at + 1..])?;
        }
    }
    Ok(())
}

/// Every `&` of `raw` starts a reference.
fn references(raw: &[u8]) -> Result<(), String> {
    memchr::memchr_iter(b'&', raw).try_for_each(|at| reference(&raw[at + 1..]))
}

/// `rest`, the bytes after an `&`, start `name;` (a predefined entity),
/// `#n;` or `#xh;` (a `Char`).
fn reference(rest: &[u8]) -> Result<(), String> {
    let Some(end) = rest.iter().position(|&b| b == b';') else {
        return Err("an '&' that starts no reference".into());
    };
    let body = &rest[..end];
    let shown = || String::from_utf8_lossy(&body[..body.len().min(20)]).into_owned();
    let code = if let Some(hex) = body.strip_prefix(b"#x") {
        (!hex.is_empty() && hex.iter().all(u8::is_ascii_hexdigit))
            .then(|| u32::from_str_radix(std::str::from_utf8(hex).ok()?, 16).ok())
            .flatten()
    } else if let Some(dec) = body.strip_prefix(b"#") {
        (!dec.is_empty() && dec.iter().all(u8::is_ascii_digit))
            .then(|| std::str::from_utf8(dec).ok()?.parse::<u32>().ok())
            .flatten()
    } else if matches!(body, b"lt" | b"gt" | b"amp" | b"apos" | b"quot") {
        return Ok(());
    } else {
        return Err(format!("an undefined entity &{};", shown()));
    };
    let legal = code.is_some_and(
        |c| matches!(c, 0x9 | 0xA | 0xD | 0x20..=0xD7FF | 0xE000..=0xFFFD | 0x10000..=0x10FFFF),
    );
    if legal {
        Ok(())
    } else {
        Err(format!(
            "a character reference &{}; to no XML character",
            shown()
        ))
    }
}

/// An XML declaration's content, `xml` and its pseudo-attributes (§2.8):
/// `version`, then optionally `encoding` and `standalone` (`yes` or `no`),
/// in that order and once each. The version is checked as expat checks it
/// (`doParseXmlDecl` in `xmltok.c`: any run of ASCII letters, digits, `.`,
/// `-` and `_`, empty included), not as §2.8's `VersionNum` (`1.` and
/// digits): VTK 9.7.2 reads a file declaring `version="2"`, `"x"` or `""`
/// (session 18, finding 69: three fuzzed `.vtu` files declaring version 2,
/// refused with the false "VTK's parser (expat) refuses the file").
fn declaration(raw: &[u8]) -> Result<(), String> {
    start_tag(raw).map_err(|e| e.replace("start tag", "XML declaration"))?;
    let text = String::from_utf8_lossy(raw);
    let mut rest = text["xml".len().min(text.len())..].trim_start();
    let mut order = ["version", "encoding", "standalone"].iter();
    let mut first = true;
    while !rest.is_empty() {
        let (name, after) = rest.split_once('=').unwrap_or((rest, ""));
        let name = name.trim_end();
        let after = after.trim_start();
        let quote = after.chars().next().unwrap_or('"');
        let value = after[1.min(after.len())..]
            .split(quote)
            .next()
            .unwrap_or("");
        rest = after[(value.len() + 2).min(after.len())..].trim_start();
        let known = order.by_ref().any(|&n| n == name);
        let valid = match name {
            "version" => value
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'-' | b'_')),
            "encoding" => value
                .bytes()
                .next()
                .is_some_and(|b| b.is_ascii_alphabetic()),
            "standalone" => matches!(value, "yes" | "no"),
            _ => false,
        };
        if !known || !valid || (first && name != "version") {
            return Err(format!("a malformed XML declaration <?{text}?>"));
        }
        first = false;
    }
    if first {
        return Err(format!("an XML declaration without a version <?{text}?>"));
    }
    Ok(())
}

/// A comment's text (§2.5): no `--`, and not ending in `-`.
pub(crate) fn comment(raw: &[u8]) -> Result<(), String> {
    if memchr::memmem::find(raw, b"--").is_some() || raw.last() == Some(&b'-') {
        return Err("\"--\" in a comment".into());
    }
    Ok(())
}

/// The document-level rules, fed one quick-xml event at a time: an XML
/// declaration only at the start (§2.8), one root element with nothing but
/// white space, comments and processing instructions around it (§2.1),
/// and every tag, text and comment well-formed.
pub(crate) struct Document {
    depth: usize,
    root_closed: bool,
    /// The document type declaration declares entities (expat expands
    /// them; this check does not).
    declares_entities: bool,
    /// Where VTK's parser stops reading the file as XML.
    stop: AppendedStop,
    /// The first rule broken.
    pub(crate) error: Option<String>,
}

/// The refusal of a byte XML does not allow, if `xml` holds one (§2.2).
pub(crate) fn non_char(xml: &[u8]) -> Option<String> {
    first_non_char(xml).map(|at| {
        format!(
            "byte {at} (0x{:02x}) is a character XML does not allow; VTK's parser \
             (expat) refuses the file",
            xml[at]
        )
    })
}

impl Document {
    /// The rules for `xml`, whose events are to come; a byte XML does not
    /// allow is its first error.
    pub(crate) fn new(xml: &[u8]) -> Document {
        Document {
            depth: 0,
            root_closed: false,
            declares_entities: false,
            stop: AppendedStop::new(xml),
            error: non_char(xml),
        }
    }

    /// The first rule `xml` breaks, read on its own, or the error that
    /// stops quick-xml reading it. The scan of a file's arrays checks the
    /// same as it reads (`XmlArrays::scan`); this is for the bytes it does
    /// not see: the arrays VTK skips are blanked before it, and expat,
    /// which reads them all the same, refuses the file if they are not
    /// well-formed (a fuzzed `Cells` array whose start tag was
    /// `type="UInt="density" …`, session 15).
    pub(crate) fn first_error(xml: &[u8]) -> Option<String> {
        use quick_xml::events::Event;
        let mut doc = Document::new(xml);
        if doc.error.is_some() {
            return doc.error;
        }
        let mut reader = quick_xml::Reader::from_reader(xml);
        reader.config_mut().expand_empty_elements = true;
        let bom = xml.starts_with(b"\xEF\xBB\xBF");
        loop {
            let start = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
            let event = reader.read_event();
            let end = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
            match event {
                Ok(Event::Eof) => return None,
                Ok(event) => doc.event(&event, start, end, bom),
                Err(e) => return Some(doc.not_well_formed(e, start)),
            }
            if doc.error.is_some() {
                return doc.error;
            }
        }
    }

    /// Check `event`, bytes `start..end` of the document.
    pub(crate) fn event(
        &mut self,
        event: &quick_xml::events::Event,
        start: usize,
        end: usize,
        bom: bool,
    ) {
        use quick_xml::events::Event;
        if self.error.is_some() {
            return;
        }
        if let Some(why) = self.stop.event(event, start, end, self.depth) {
            self.error = Some(why);
            return;
        }
        let outside = self.depth == 0;
        let result = match event {
            Event::Decl(_) if start > if bom { 3 } else { 0 } => {
                Err("an XML declaration not at the start of the file".to_string())
            }
            Event::Decl(d) => declaration(d),
            Event::PI(p) if p.target().eq_ignore_ascii_case(b"xml") => {
                Err("an XML declaration not at the start of the file".to_string())
            }
            // `PITarget (S Char*)?` (§2.6): a name, then white space or the
            // end (finding 84, session 20: expat refused `<?x+<xml …?>`,
            // which psi-render read).
            Event::PI(p) => {
                let raw: &[u8] = p;
                match name(raw) {
                    Some(n) if raw.get(n).is_none_or(|&b| is_space(b)) => Ok(()),
                    _ => {
                        let shown = String::from_utf8_lossy(&raw[..raw.len().min(30)]);
                        Err(format!(
                            "a processing instruction <?{shown}…> whose target is not a name"
                        ))
                    }
                }
            }
            Event::Start(_) if outside && self.root_closed => {
                Err("a second element after the root element".to_string())
            }
            Event::Start(e) => {
                self.depth += 1;
                start_tag(e)
            }
            Event::End(_) => {
                self.depth = self.depth.saturating_sub(1);
                self.root_closed |= self.depth == 0;
                Ok(())
            }
            Event::Text(t) if outside => {
                if t.iter().all(|&b| is_space(b)) {
                    Ok(())
                } else {
                    Err("text outside the root element".to_string())
                }
            }
            Event::Text(t) => char_data(t),
            Event::CData(_) if outside => Err("CDATA outside the root element".to_string()),
            Event::Comment(c) => comment(c),
            Event::DocType(d) => {
                self.declares_entities |= memchr::memmem::find(d, b"<!ENTITY").is_some();
                Ok(())
            }
            _ => Ok(()),
        };
        if let Err(e) = result {
            // An entity the file's DTD may declare: expat reads it, so the
            // refusal is psi-render's own (fuzz/scale.py, session 10: the
            // message had said VTK refuses such files, and VTK read them).
            if e.contains("an undefined entity") && self.declares_entities {
                self.error = Some(format!(
                    "the XML uses an entity its document type declaration may declare \
                     ({e}, byte {start}), which psi-render does not expand; VTK files have \
                     no DTD, and VTK's parser would read it"
                ));
                return;
            }
            self.error = Some(self.not_well_formed(e, start));
        }
    }

    /// The refusal of a file that is not well-formed at byte `byte`: VTK
    /// refuses it, unless its parser has stopped before, at the appended
    /// data (session 23: VTK 9.7.2 read the 21 probe files with `<a></b>`,
    /// `&nbsp;`, an open comment, a second `</VTKFile>` or an element after
    /// `</AppendedData>`, or without its end tags; psi-render had said VTK
    /// refuses those that are not well-formed).
    pub(crate) fn not_well_formed(&self, what: impl std::fmt::Display, byte: usize) -> String {
        if self.stop.stopped_before(byte) {
            format!(
                "the XML after the appended data's start tag is not well-formed: {what} \
                 (byte {byte}); VTK does not read that part as XML, but psi-render's \
                 reader (vtkio) does"
            )
        } else {
            not_well_formed(what, byte)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_tags_follow_the_grammar() {
        for ok in [
            "a",
            "DataArray type=\"Float32\" Name='x y' format = \"ascii\" ",
            "a b=\"&lt;&#60;&#x3C;\"",
            "VTKFile xmlns:v=\"u\"",
        ] {
            start_tag(ok.as_bytes()).unwrap();
        }
        for (bad, why) in [
            ("", "no element name"),
            ("1a", "no element name"),
            ("a b", "without '='"),
            ("a b=c", "without quotes"),
            ("a b=\"c\"d=\"e\"", "no white space"),
            ("a b=\"c", "unterminated"),
            ("a b=\"<\"", "'<'"),
            (
                &(String::from("a")
                    + &(0..257).map(|i| format!(" x{i}=\"1\"")).collect::<String>()),
                "more than 256 attributes",
            ),
            ("a b=\"&x;\"", "undefined entity"),
            ("a b=\"1\" b=\"2\"", "given twice"),
            ("a 0.2 b=\"1\"", "without a name"),
        ] {
            let e = start_tag(bad.as_bytes()).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }

    #[test]
    fn declarations_follow_the_grammar() {
        for ok in [
            "xml version=\"1.0\"",
            "xml version='1.1' encoding=\"UTF-8\" standalone=\"yes\"",
            "xml version=\"1.0\" standalone='no' ",
            // (expat's reading of a version, which VTK 9.7.2 follows.)
            "xml version=\"2.0\"",
            "xml version=\"\"",
            "xml version='1.x-a_B'",
        ] {
            declaration(ok.as_bytes()).unwrap();
        }
        for bad in [
            "xml",
            "xml encoding=\"UTF-8\" version=\"1.0\"",
            "xml version=\"1.0+\"",
            "xml version=\" 1.0\"",
            "xml version=\"1.0\" note=\"x\"",
            "xml version=\"1.0\" version=\"1.0\"",
            "xml version=\"1.0\" standalone=\"maybe\"",
            "xml version=\"1.0\"encoding=\"UTF-8\"",
        ] {
            assert!(declaration(bad.as_bytes()).is_err(), "{bad}");
        }
    }

    #[test]
    fn references_and_characters_follow_the_grammar() {
        char_data(b"1 2 &amp; &#9; &#x10FFFF;").unwrap();
        for bad in [
            &b"&#0;"[..],
            b"&#xD800;",
            b"&#7439327;",
            b"& ",
            b"&#;",
            b"a]]>b",
        ] {
            assert!(char_data(bad).is_err(), "{bad:?}");
        }
        assert_eq!(first_non_char(b"ok\t\r\n"), None);
        assert_eq!(first_non_char(b"a\x00b"), Some(1));
        assert_eq!(first_non_char("ab\u{FFFF}".as_bytes()), Some(2));
        assert_eq!(first_non_char("\u{FFFD}".as_bytes()), None);
        comment(b" fine - here ").unwrap();
        assert!(comment(b"a--b").is_err());
        assert!(comment(b"a-").is_err());
    }
}
