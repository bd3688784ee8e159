//! A lean JSON tree for reading layouts: like `serde_json::Value`, but strings (object keys
//! included) borrow from the text where they can, objects are small vectors, and an array of
//! exactly two numbers (a position) is stored inline. That saves most of the allocations a
//! large layout would cost (about half the parse time).
//!
//! Depth is bounded by serde_json's recursion limit (128), as for `Value`.

use std::borrow::Cow;
use std::fmt;

use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::Number;

/// A JSON value.
#[derive(Clone, Debug)]
pub(super) enum Lean<'a> {
    Null,
    Bool,
    Number(Number),
    String(Cow<'a, str>),
    /// An array of exactly two numbers.
    Pair(Number, Number),
    /// Any other array.
    Array(Vec<Lean<'a>>),
    /// An object's members in file order.
    Object(Vec<(Cow<'a, str>, Lean<'a>)>),
}

impl<'a> Lean<'a> {
    /// "a string", "an array", ... for messages.
    pub(super) fn what(&self) -> &'static str {
        match self {
            Lean::Null => "null",
            Lean::Bool => "a boolean",
            Lean::Number(_) => "a number",
            Lean::String(_) => "a string",
            Lean::Pair(..) | Lean::Array(_) => "an array",
            Lean::Object(_) => "an object",
        }
    }

    /// The members, if an object.
    pub(super) fn as_object(&self) -> Option<Obj<'_, 'a>> {
        match self {
            Lean::Object(m) => Some(Obj(m)),
            _ => None,
        }
    }

    /// The elements, if an array.
    pub(super) fn as_array(&self) -> Option<Cow<'_, [Lean<'a>]>> {
        match self {
            Lean::Array(v) => Some(Cow::Borrowed(v)),
            Lean::Pair(x, y) => Some(Cow::Owned(vec![
                Lean::Number(x.clone()),
                Lean::Number(y.clone()),
            ])),
            _ => None,
        }
    }

    pub(super) fn is_number(&self) -> bool {
        matches!(self, Lean::Number(_))
    }

    pub(super) fn is_array(&self) -> bool {
        matches!(self, Lean::Pair(..) | Lean::Array(_))
    }
}

/// An object's members.
#[derive(Clone, Copy)]
pub(super) struct Obj<'o, 'a>(pub(super) &'o [(Cow<'a, str>, Lean<'a>)]);

impl<'o, 'a> Obj<'o, 'a> {
    /// The member `key`; of repeated members the last one, as serde_json does.
    pub(super) fn get(&self, key: &str) -> Option<&'o Lean<'a>> {
        self.0.iter().rev().find(|(k, _)| k == key).map(|(_, v)| v)
    }
}

/// Parses JSON text into a [`Lean`] tree.
pub(super) fn from_str(text: &str) -> Result<Lean<'_>, serde_json::Error> {
    serde_json::from_str(text)
}

/// Parses JSON bytes into a [`Lean`] tree.
pub(super) fn from_slice(bytes: &[u8]) -> Result<Lean<'_>, serde_json::Error> {
    serde_json::from_slice(bytes)
}

struct LeanVisitor;

impl<'de> Visitor<'de> for LeanVisitor {
    type Value = Lean<'de>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_bool<E>(self, _: bool) -> Result<Lean<'de>, E> {
        Ok(Lean::Bool)
    }

    fn visit_i64<E>(self, i: i64) -> Result<Lean<'de>, E> {
        Ok(Lean::Number(i.into()))
    }

    fn visit_u64<E>(self, u: u64) -> Result<Lean<'de>, E> {
        Ok(Lean::Number(u.into()))
    }

    fn visit_f64<E>(self, f: f64) -> Result<Lean<'de>, E> {
        Ok(Number::from_f64(f).map_or(Lean::Null, Lean::Number))
    }

    fn visit_str<E>(self, s: &str) -> Result<Lean<'de>, E> {
        Ok(Lean::String(Cow::Owned(s.to_owned())))
    }

    fn visit_borrowed_str<E>(self, s: &'de str) -> Result<Lean<'de>, E> {
        Ok(Lean::String(Cow::Borrowed(s)))
    }

    fn visit_string<E>(self, s: String) -> Result<Lean<'de>, E> {
        Ok(Lean::String(Cow::Owned(s)))
    }

    fn visit_unit<E>(self) -> Result<Lean<'de>, E> {
        Ok(Lean::Null)
    }

    fn visit_none<E>(self) -> Result<Lean<'de>, E> {
        Ok(Lean::Null)
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Lean<'de>, D::Error> {
        Lean::deserialize(d)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Lean<'de>, A::Error> {
        let Some(first) = seq.next_element::<Lean<'de>>()? else {
            return Ok(Lean::Array(Vec::new()));
        };
        let Some(second) = seq.next_element::<Lean<'de>>()? else {
            return Ok(Lean::Array(vec![first]));
        };
        let mut items = match (first, second) {
            (Lean::Number(x), Lean::Number(y)) => match seq.next_element::<Lean<'de>>()? {
                None => return Ok(Lean::Pair(x, y)),
                Some(third) => vec![Lean::Number(x), Lean::Number(y), third],
            },
            (first, second) => vec![first, second],
        };
        while let Some(v) = seq.next_element()? {
            items.push(v);
        }
        Ok(Lean::Array(items))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Lean<'de>, A::Error> {
        let mut members = Vec::new();
        while let Some(Key(k)) = map.next_key::<Key<'de>>()? {
            let v = map.next_value::<Lean<'de>>()?;
            members.push((k, v));
        }
        Ok(Lean::Object(members))
    }
}

impl<'de> Deserialize<'de> for Lean<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Lean<'de>, D::Error> {
        d.deserialize_any(LeanVisitor)
    }
}

/// An object key, borrowed from the text where possible.
struct Key<'a>(Cow<'a, str>);

struct KeyVisitor;

impl<'de> Visitor<'de> for KeyVisitor {
    type Value = Key<'de>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("an object key")
    }

    fn visit_str<E>(self, s: &str) -> Result<Key<'de>, E> {
        Ok(Key(Cow::Owned(s.to_owned())))
    }

    fn visit_borrowed_str<E>(self, s: &'de str) -> Result<Key<'de>, E> {
        Ok(Key(Cow::Borrowed(s)))
    }

    fn visit_string<E>(self, s: String) -> Result<Key<'de>, E> {
        Ok(Key(Cow::Owned(s)))
    }
}

impl<'de> Deserialize<'de> for Key<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Key<'de>, D::Error> {
        d.deserialize_str(KeyVisitor)
    }
}
