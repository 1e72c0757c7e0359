//! What vtkio's XML reader says when it refuses a file, in words.
//!
//! vtkio 0.7 prints its XML errors with `{:?}` of the error inside
//! ("XML error: Deserialization error: InvalidXml(IllFormed(MismatchedEndTag
//! { expected: \"PointData\", found: \"Cells\" }))"). The errors inside, of
//! quick-xml, base64 and the standard library, have readable `Display`s of
//! their own ("ill-formed document: expected `</PointData>`, but `</Cells>`
//! was found"): this names what failed and gives theirs. Session 17 counted
//! 1,614 such refusals among the `.vtu` corpus's and a fuzz run's files,
//! every one in Rust's debug notation.

use vtkio::xml::{Error as XmlError, ValidationError};

/// `e` as one line saying what in the file vtkio could not read.
pub(crate) fn describe(e: &vtkio::Error) -> String {
    match e {
        vtkio::Error::XML(e) => xml(e),
        e => e.to_string(),
    }
}

/// Whether `e` is vtkio refusing a word of an ASCII array as no value of
/// the array's type (its message then names no array).
pub(crate) fn is_ascii_word(e: &vtkio::Error) -> bool {
    matches!(
        e,
        vtkio::Error::XML(XmlError::Validation(
            ValidationError::ParseInt(_) | ValidationError::ParseFloat(_)
        ))
    )
}

fn xml(e: &XmlError) -> String {
    match e {
        XmlError::XML(e) => not_well_formed(e),
        XmlError::Deserialization(e) => deserialization(e),
        XmlError::Validation(e) => validation(e),
        XmlError::Base64Decode(e) => base64(e),
        XmlError::Model(e) => format!("vtkio cannot make a mesh of it: {e}"),
        XmlError::IO(e) => format!("vtkio's XML reader failed to read it: {e}"),
        e => e.to_string(),
    }
}

fn not_well_formed(e: &quick_xml::Error) -> String {
    format!("the XML is not well-formed: {e}")
}

fn base64(e: &base64::DecodeError) -> String {
    format!("an array's base64 text does not decode: {e}")
}

fn deserialization(e: &quick_xml::DeError) -> String {
    use quick_xml::DeError;
    match e {
        DeError::InvalidXml(e) => not_well_formed(e),
        // serde's words: "unknown field `PointData`, expected `DataArray`",
        // "missing field `type`", vtkio's "Cells data arrays must contain
        // three DataArrays named …".
        DeError::Custom(s) => format!("its elements are not those of a VTK XML file: {s}"),
        DeError::InvalidInt(e) => format!("an attribute VTK reads as an integer is not one ({e})"),
        DeError::InvalidFloat(e) => format!("an attribute VTK reads as a number is not one ({e})"),
        DeError::UnexpectedEof => "the file ends inside an element".to_string(),
        e => format!("its XML does not read as a VTK file: {e}"),
    }
}

fn validation(e: &ValidationError) -> String {
    match e {
        ValidationError::ParseInt(e) => {
            format!("an array's ASCII values are not all integers ({e})")
        }
        ValidationError::ParseFloat(e) => {
            format!("an array's ASCII values are not all numbers ({e})")
        }
        ValidationError::Base64Decode(e) => base64(e),
        ValidationError::Deserialize(e) => deserialization(e),
        ValidationError::DataArraySizeMismatch {
            name,
            expected,
            actual,
        } => format!("the array \"{name}\" holds {actual} values where its piece needs {expected}"),
        // (vtkio: a cell array's values do not convert to its indices,
        // offsets or type codes, or an appended array has no AppendedData.)
        ValidationError::InvalidDataFormat => "the cells' connectivity, offsets or types hold \
             a value out of range (negative, or a type code over 255), or an appended array \
             has no AppendedData element to read from"
            .to_string(),
        ValidationError::MissingCompressionLibrary(vtkio::xml::Compressor::LZMA) => {
            "its arrays are LZMA-compressed, which psi-render's VTK XML reader (vtkio 0.7, \
             built without LZMA) cannot read; save it with zlib or LZ4 compression, or none"
                .to_string()
        }
        // The others' own words are plain ("Invalid cell type: 99",
        // "VTKFile type doesn't match internal data set definition").
        e => format!("vtkio cannot read it: {e}"),
    }
}
