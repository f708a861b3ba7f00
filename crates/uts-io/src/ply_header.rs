//! The PLY header: format line, elements, scalar and list properties.
//!
//! Grammar (Turk's PLY 1.0): `ply`, `format ascii|binary_little_endian|
//! binary_big_endian 1.0`, any number of `comment`/`obj_info` lines,
//! `element NAME COUNT` followed by its `property TYPE NAME` or
//! `property list COUNT_TYPE ITEM_TYPE NAME` lines, and `end_header`.
//! Types are `char uchar short ushort int uint float double` and their
//! sized aliases `int8 uint8 int16 uint16 int32 uint32 float32 float64`.
//! An unknown type makes the layout of the body unknowable, so it is an
//! error ([`ReadErrorKind::UnknownPlyType`]) naming the header line.

use crate::error::{excerpt, Location, ReadErrorKind};

/// How the body is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Encoding {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Size in bytes in a binary body.
    pub(crate) fn size(self) -> u64 {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// True for `float` and `double`.
    pub(crate) fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }
}

/// A property's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PropertyType {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

/// One property of an element.
#[derive(Clone, Debug)]
pub(crate) struct Property {
    pub name: String,
    pub ty: PropertyType,
    /// Header line that declared it.
    pub line: u64,
}

/// One element: name, declared count, properties.
#[derive(Clone, Debug)]
pub(crate) struct Element {
    pub name: String,
    pub count: u64,
    pub properties: Vec<Property>,
    /// Header line that declared it.
    pub line: u64,
}

impl Element {
    /// The least number of body bytes one item takes: the scalar sizes and
    /// list counts (binary), or one character and one separator per
    /// property (ASCII).
    pub(crate) fn min_item_bytes(&self, enc: Encoding) -> u64 {
        self.properties
            .iter()
            .map(|p| match (enc, p.ty) {
                (Encoding::Ascii, _) => 2,
                (_, PropertyType::Scalar(s)) => s.size(),
                (_, PropertyType::List { count, .. }) => count.size(),
            })
            .sum()
    }

    /// The property named `name`, with its position.
    pub(crate) fn property(&self, name: &str) -> Option<(usize, &Property)> {
        self.properties
            .iter()
            .enumerate()
            .find(|(_, p)| p.name == name)
    }
}

/// A parsed header and where the body starts.
#[derive(Clone, Debug)]
pub(crate) struct Header {
    pub encoding: Encoding,
    pub elements: Vec<Element>,
    /// Byte offset of the first body byte.
    pub body_offset: u64,
    /// Number of lines in the header (the body's first line is this + 1).
    pub lines: u64,
}

fn syntax(line: u64, message: String) -> ReadErrorKind {
    ReadErrorKind::Syntax {
        at: Location::Line(line),
        message,
    }
}

/// Parses the header at the start of `bytes`.
pub(crate) fn parse(bytes: &[u8]) -> Result<Header, ReadErrorKind> {
    let mut pos = 0usize;
    let mut line_no = 0u64;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let rest = &bytes[pos..];
        let Some(nl) = rest.iter().position(|&b| b == b'\n') else {
            return Err(syntax(
                line_no + 1,
                "the header has no `end_header` line".into(),
            ));
        };
        line_no += 1;
        let raw = &rest[..nl];
        pos += nl + 1;
        let text = std::str::from_utf8(raw)
            .map_err(|_| syntax(line_no, "the header line is not text".into()))?
            .trim_end_matches('\r');
        let mut w = text.split_whitespace();
        let keyword = w.next();
        if line_no == 1 {
            if text.trim() != "ply" {
                return Err(syntax(
                    1,
                    "a PLY file must start with the line `ply`".into(),
                ));
            }
            continue;
        }
        match keyword {
            Some("format") => {
                let f = w.next().unwrap_or("");
                encoding = Some(match f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::BinaryLittleEndian,
                    "binary_big_endian" => Encoding::BinaryBigEndian,
                    _ => {
                        return Err(ReadErrorKind::UnsupportedPly {
                            at: Location::Line(line_no),
                            message: format!(
                                "unknown PLY format `{}` (known: ascii, binary_little_endian, binary_big_endian)",
                                excerpt(f)
                            ),
                        })
                    }
                });
                match w.next() {
                    Some("1.0") | Some("1") => {}
                    v => {
                        return Err(ReadErrorKind::UnsupportedPly {
                            at: Location::Line(line_no),
                            message: format!(
                                "unsupported PLY version `{}` (only 1.0)",
                                excerpt(v.unwrap_or(""))
                            ),
                        })
                    }
                }
            }
            Some("comment") | Some("obj_info") | None => {}
            Some("element") => {
                let (Some(name), Some(count)) = (w.next(), w.next()) else {
                    return Err(syntax(line_no, "expected `element NAME COUNT`".into()));
                };
                let count: u64 = count.parse().map_err(|_| ReadErrorKind::NotANumber {
                    at: Location::Line(line_no),
                    token: excerpt(count),
                    expected: "an element count",
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    line: line_no,
                });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(syntax(line_no, "a property before any element".into()));
                };
                let toks: Vec<&str> = w.collect();
                let scalar = |s: &str| {
                    Scalar::parse(s).ok_or_else(|| ReadErrorKind::UnknownPlyType {
                        at: Location::Line(line_no),
                        type_name: excerpt(s),
                    })
                };
                let (ty, name) = match toks.as_slice() {
                    ["list", c, i, name] => (
                        PropertyType::List {
                            count: scalar(c)?,
                            item: scalar(i)?,
                        },
                        *name,
                    ),
                    ["list", ..] => {
                        return Err(syntax(
                            line_no,
                            "expected `property list COUNT_TYPE ITEM_TYPE NAME`".into(),
                        ))
                    }
                    [t, name] => (PropertyType::Scalar(scalar(t)?), *name),
                    _ => return Err(syntax(line_no, "expected `property TYPE NAME`".into())),
                };
                if let PropertyType::List { count, .. } = ty {
                    if count.is_float() {
                        return Err(ReadErrorKind::UnsupportedPly {
                            at: Location::Line(line_no),
                            message: "a list count must have an integer type".into(),
                        });
                    }
                }
                el.properties.push(Property {
                    name: name.to_string(),
                    ty,
                    line: line_no,
                });
            }
            Some("end_header") => break,
            Some(other) => {
                return Err(syntax(
                    line_no,
                    format!("unknown header keyword `{}`", excerpt(other)),
                ))
            }
        }
    }
    let encoding = encoding.ok_or_else(|| syntax(2, "the header has no `format` line".into()))?;
    Ok(Header {
        encoding,
        elements,
        body_offset: pos as u64,
        lines: line_no,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_elements_and_lists() {
        let h = parse(
            b"ply\r\nformat binary_big_endian 1.0\ncomment x\nelement vertex 3\nproperty float32 x\n\
              property double y\nelement face 1\nproperty list uint8 int vertex_index\nend_header\nBODY",
        )
        .unwrap();
        assert_eq!(h.encoding, Encoding::BinaryBigEndian);
        assert_eq!(h.elements.len(), 2);
        assert_eq!(h.elements[0].min_item_bytes(h.encoding), 12);
        assert_eq!(h.elements[1].min_item_bytes(h.encoding), 1);
        assert_eq!(h.body_offset as usize, h.body_offset as usize);
        assert_eq!(&b"ply\r\nformat binary_big_endian 1.0\ncomment x\nelement vertex 3\nproperty float32 x\n\
              property double y\nelement face 1\nproperty list uint8 int vertex_index\nend_header\nBODY"[h.body_offset as usize..], b"BODY");
    }

    #[test]
    fn unknown_type_and_format_are_typed_errors() {
        assert!(matches!(
            parse(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n"),
            Err(ReadErrorKind::UnknownPlyType {
                at: Location::Line(4),
                ..
            })
        ));
        assert!(matches!(
            parse(b"ply\nformat binary_middle_endian 1.0\nend_header\n"),
            Err(ReadErrorKind::UnsupportedPly {
                at: Location::Line(2),
                ..
            })
        ));
        assert!(matches!(
            parse(b"ply\nformat ascii 1.0\nelement vertex 1\n"),
            Err(ReadErrorKind::Syntax { .. })
        ));
    }
}
