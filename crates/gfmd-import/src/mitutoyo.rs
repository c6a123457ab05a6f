//! Mitutoyo SurfTest spreadsheets (.xlsx): stylus profiles, refused with what they hold. Any
//! other spreadsheet is refused too, with the way out.

use super::{Format, Measured};
use gfmd::error::{Error, Result};
use quick_xml::events::Event;
use std::collections::HashMap;

pub(super) const FORMAT: Format = Format {
    name: "mitutoyo",
    description:
        "Mitutoyo SurfTest spreadsheet (.xlsx; holds profiles: refused, as is any spreadsheet)",
    extensions: &["xlsx"],
    detect: |b, _| b.starts_with(b"PK\x03\x04") && contains(b, b"xl/workbook.xml"),
    read: |b, _| mitutoyo(b),
};

/// Inflated bytes read of one part of the workbook at most.
const MAX_PART: u64 = 256 << 20;

fn contains(b: &[u8], what: &[u8]) -> bool {
    b.windows(what.len()).any(|w| w == what)
}

/// A part of the zip, inflated (at most [`MAX_PART`] bytes).
fn part(zip: &mut zip::ZipArchive<std::io::Cursor<&[u8]>>, name: &str) -> Result<Vec<u8>> {
    let entry = zip
        .by_name(name)
        .map_err(|_| Error::input(format!("the spreadsheet lacks its part {name}")))?;
    super::limits::read_at_most(entry, MAX_PART, &format!("the spreadsheet's part {name}"))
}

/// Attribute `key` (qualified name as written, e.g. "r:id") of an element.
fn attr(e: &quick_xml::events::BytesStart, key: &[u8]) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.as_ref() == key)
        .map(|a| String::from_utf8_lossy(&a.value).into_owned())
}

/// Every `element` start (or empty) tag of an XML part: its attributes `keys`.
fn elements(xml: &[u8], element: &[u8], keys: &[&[u8]]) -> Result<Vec<Vec<Option<String>>>> {
    let mut reader = quick_xml::Reader::from_reader(xml);
    let mut buf = Vec::new();
    let mut out = Vec::new();
    loop {
        match reader.read_event_into(&mut buf) {
            Ok(Event::Start(e)) | Ok(Event::Empty(e)) if e.local_name().as_ref() == element => {
                out.push(keys.iter().map(|k| attr(&e, k)).collect());
            }
            Ok(Event::Eof) => return Ok(out),
            Err(e) => return Err(Error::input(format!("the spreadsheet's XML is corrupt: {e}"))),
            _ => {}
        }
        buf.clear();
    }
}

/// Cells with a value in column `col` of a worksheet.
fn values_in_column(xml: &[u8], col: &str) -> Result<usize> {
    let mut reader = quick_xml::Reader::from_reader(xml);
    let mut buf = Vec::new();
    let (mut in_cell, mut n) = (false, 0);
    loop {
        match reader.read_event_into(&mut buf) {
            Ok(Event::Start(e)) if e.local_name().as_ref() == b"c" => {
                in_cell = attr(&e, b"r").is_some_and(|r| {
                    r.strip_prefix(col).is_some_and(|d| d.starts_with(|c: char| c.is_ascii_digit()))
                });
            }
            Ok(Event::Start(e)) if in_cell && e.local_name().as_ref() == b"v" => {
                n += 1;
                in_cell = false;
            }
            Ok(Event::End(e)) if e.local_name().as_ref() == b"c" => in_cell = false,
            Ok(Event::Eof) => return Ok(n),
            Err(e) => return Err(Error::input(format!("the spreadsheet's XML is corrupt: {e}"))),
            _ => {}
        }
        buf.clear();
    }
}

/// A Mitutoyo SurfTest export: a workbook with the sheets "Certificate" (date, cut-off) and
/// "DATA" (roughness results in column A, the profile's positions and heights in columns E and
/// F). It holds one line scan; the error says how many points.
pub fn mitutoyo(bytes: &[u8]) -> Result<Measured> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| Error::input(format!("not a readable zip (xlsx) archive: {e}")))?;
    let workbook = part(&mut zip, "xl/workbook.xml")?;
    let sheets: HashMap<String, String> = elements(&workbook, b"sheet", &[b"name", b"r:id"])?
        .into_iter()
        .filter_map(|v| Some((v[0].clone()?, v[1].clone()?)))
        .collect();
    let not_ours = || {
        Error::input(format!(
            "a spreadsheet (sheets {:?}) that is not a Mitutoyo SurfTest export; spreadsheets are \
             not read: save the heights as a text matrix (CSV, a row of heights per line) and \
             give --pixel-size and --unit",
            {
                let mut v: Vec<&String> = sheets.keys().collect();
                v.sort();
                v
            }
        ))
    };
    let (Some(id), true) = (sheets.get("DATA"), sheets.contains_key("Certificate")) else {
        return Err(not_ours());
    };
    let rels = part(&mut zip, "xl/_rels/workbook.xml.rels")?;
    let target = elements(&rels, b"Relationship", &[b"Id", b"Target"])?
        .into_iter()
        .find(|v| v[0].as_deref() == Some(id.as_str()))
        .and_then(|v| v[1].clone())
        .ok_or_else(|| Error::input(format!("the spreadsheet's sheet DATA ({id}) has no part")))?;
    let path = match target.strip_prefix('/') {
        Some(abs) => abs.to_string(),
        None => format!("xl/{target}"),
    };
    let sheet = part(&mut zip, &path)?;
    let n = values_in_column(&sheet, "F")?;
    Err(Error::input(format!(
        "this Mitutoyo SurfTest spreadsheet holds a line scan of {n} points (a stylus profile, \
         sheet DATA columns E and F), not a 2-D map; gfmd needs an areal topography"
    )))
}
