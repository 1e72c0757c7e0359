//! Where VTK's XML parser stops reading a `.vtu` as XML (finding 89,
//! session 23). `vtkXMLDataParser::ParseBuffer` searches the file's bytes
//! for the first `<AppendedData`, hands expat the bytes up to the `>` after
//! it, and then ends the document itself with `/>` and `</VTKFile>`: what
//! follows is never parsed, so the appended data may be raw bytes. That
//! holds wherever the thirteen bytes are, so VTK 9.7.2 refuses the file or
//! reads other elements than vtkio when they are not the start of the
//! document's `AppendedData` element, after the data set, as a child of the
//! root, with no `>` in its attributes' values. A probe of such places
//! (`fuzz/vtk_edits.py appended`, 938 files of 7 seeds) found 298 files
//! that psi-render read and VTK refused: `<!-- <AppendedData -->` (VTK:
//! "unclosed token"), `<?x <AppendedData?>`, an element `<AppendedDataX/>`,
//! the appended data before `UnstructuredGrid` ("Cannot find
//! UnstructuredGrid element in file"), and `x=">"` in its start tag.

use quick_xml::events::Event;

/// The bytes VTK's parser stops at.
const PATTERN: &[u8] = b"<AppendedData";

/// The first `<AppendedData` of a file, and whether VTK's parser reads the
/// file up to it as vtkio reads the file, as [`super::xml_syntax::Document`]
/// meets its events.
pub(crate) struct AppendedStop {
    /// Where the first `<AppendedData` is, until the event holding it is met.
    at: Option<usize>,
    /// Whether the root's `UnstructuredGrid` element has started.
    data_set: bool,
    /// Where VTK's parser stopped: the end of the first `<AppendedData`'s
    /// start tag, when it is the document's `AppendedData` element.
    stopped: Option<usize>,
}

impl AppendedStop {
    pub(crate) fn new(xml: &[u8]) -> AppendedStop {
        AppendedStop {
            at: memchr::memmem::find(xml, PATTERN),
            data_set: false,
            stopped: None,
        }
    }

    /// Note `event`, of bytes `start..end`, met with `depth` elements open
    /// around it; the refusal, if the first `<AppendedData` is in it and is
    /// not where VTK's parser may stop.
    pub(crate) fn event(
        &mut self,
        event: &Event,
        start: usize,
        end: usize,
        depth: usize,
    ) -> Option<String> {
        if let Event::Start(e) = event {
            self.data_set |= depth == 1 && e.name().as_ref() == b"UnstructuredGrid";
        }
        let at = self.at.filter(|&at| (start..end).contains(&at))?;
        self.at = None;
        let what = match event {
            Event::Start(e) if e.name().as_ref() == b"AppendedData" && at == start => {
                if depth != 1 {
                    "starts an AppendedData element that is not a child of the root"
                } else if !self.data_set {
                    "starts an AppendedData element before the UnstructuredGrid element"
                } else if memchr::memchr(b'>', e).is_some() {
                    // (The tag's own `>` is not in its bytes.)
                    "starts an AppendedData element with '>' in an attribute value"
                } else {
                    self.stopped = Some(end);
                    return None;
                }
            }
            Event::Start(_) => "is in the name of another element",
            Event::Comment(_) => "is in a comment",
            Event::PI(_) => "is in a processing instruction",
            Event::CData(_) => "is in a CDATA section",
            Event::DocType(_) => "is in the document type declaration",
            _ => "is in the XML declaration or text",
        };
        Some(format!(
            "the first \"<AppendedData\" in the file (byte {at}) {what}: VTK's XML parser \
             stops there and ends the document itself, so VTK refuses the file or reads \
             only what comes before it"
        ))
    }

    /// Whether VTK's parser stopped before byte `at`: it does not see what
    /// is there.
    pub(crate) fn stopped_before(&self, at: usize) -> bool {
        self.stopped.is_some_and(|end| at >= end)
    }
}
