//! An engine report (any serde value) as Python data, typed as the engine types it: structs and maps
//! as dicts, tuples as tuples, strings and scalars as themselves, and every sequence of numbers (or of
//! equal-length sequences of numbers) as a NumPy array of the element's own type (f64, u32, u64, i64,
//! bool), so that a count stays an unsigned integer and a series keeps its bits.

use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use serde::ser::{self, Serialize};
use shoal_core::metrics::{Column, Series};
use std::fmt::Display;

/// `value` as Python data (see the module).
pub fn to_python<'py>(py: Python<'py>, value: &impl Serialize) -> PyResult<Bound<'py, PyAny>> {
    value.serialize(ToPython { py })?.into_py(py)
}

/// A serialization error, carried as a Python exception.
#[derive(Debug)]
pub struct Failure(PyErr);

impl Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for Failure {}

impl ser::Error for Failure {
    fn custom<T: Display>(msg: T) -> Self {
        Failure(PyValueError::new_err(msg.to_string()))
    }
}

impl From<PyErr> for Failure {
    fn from(e: PyErr) -> Self {
        Failure(e)
    }
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> Self {
        f.0
    }
}

/// A number as the engine typed it.
#[derive(Clone, Copy)]
enum Number {
    F64(f64),
    U32(u32),
    U64(u64),
    I64(i64),
    Bool(bool),
}

/// A serialized value: a number not yet placed (a sequence of them becomes an array), or Python data.
enum Out<'py> {
    Number(Number),
    Object(Bound<'py, PyAny>),
}

impl<'py> Out<'py> {
    fn into_py(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self {
            Out::Object(o) => o,
            Out::Number(Number::F64(x)) => x.into_pyobject(py)?.into_any(),
            Out::Number(Number::U32(x)) => x.into_pyobject(py)?.into_any(),
            Out::Number(Number::U64(x)) => x.into_pyobject(py)?.into_any(),
            Out::Number(Number::I64(x)) => x.into_pyobject(py)?.into_any(),
            Out::Number(Number::Bool(x)) => x.into_pyobject(py)?.to_owned().into_any(),
        })
    }
}

/// An empty sequence, as any sequence with no elements is given.
fn empty(py: Python<'_>) -> Bound<'_, PyAny> {
    PyArray1::<f64>::zeros(py, 0, false).into_any()
}

/// A run's series as [`to_python`] gives them, a dict of arrays, each column copied into its array at
/// once instead of value by value (a run's metrics are mostly these columns).
pub fn series<'py>(py: Python<'py>, series: &Series) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (name, column) in series.columns() {
        let array = match column {
            Column::F64([]) | Column::U32([]) | Column::U64([]) => empty(py),
            Column::F64(values) => PyArray1::from_slice(py, values).into_any(),
            Column::U32(values) => PyArray1::from_slice(py, values).into_any(),
            Column::U64(values) => PyArray1::from_slice(py, values).into_any(),
        };
        dict.set_item(name, array)?;
    }
    Ok(dict)
}

/// The elements of a sequence as an array when they are numbers of one type, or arrays of one length,
/// else as a list.
fn sequence<'py>(py: Python<'py>, items: Vec<Out<'py>>) -> PyResult<Bound<'py, PyAny>> {
    macro_rules! typed {
        ($variant:ident) => {
            if items
                .iter()
                .all(|x| matches!(x, Out::Number(Number::$variant(_))))
            {
                let values: Vec<_> = items
                    .iter()
                    .map(|x| match x {
                        Out::Number(Number::$variant(v)) => *v,
                        _ => unreachable!("every element was checked"),
                    })
                    .collect();
                return Ok(values.into_pyarray(py).into_any());
            }
        };
    }
    if items.is_empty() {
        return Ok(empty(py));
    }
    typed!(F64);
    typed!(U32);
    typed!(U64);
    typed!(I64);
    typed!(Bool);
    let objects: Vec<Bound<'py, PyAny>> = items
        .into_iter()
        .map(|x| x.into_py(py))
        .collect::<PyResult<_>>()?;
    let numpy = py.import("numpy")?;
    let ndarray = numpy.getattr("ndarray")?;
    let rows = objects.iter().all(|o| {
        o.is_instance(&ndarray).unwrap_or(false)
            && o.getattr("ndim").and_then(|d| d.extract::<usize>()).ok() == Some(1)
    });
    let lengths: Vec<usize> = objects.iter().filter_map(|o| o.len().ok()).collect();
    if rows && lengths.windows(2).all(|w| w[0] == w[1]) {
        return numpy.getattr("stack")?.call1((PyList::new(py, objects)?,));
    }
    Ok(PyList::new(py, objects)?.into_any())
}

struct ToPython<'py> {
    py: Python<'py>,
}

struct Seq<'py> {
    py: Python<'py>,
    items: Vec<Out<'py>>,
    tuple: bool,
}

struct Map<'py> {
    py: Python<'py>,
    dict: Bound<'py, PyDict>,
    key: Option<Bound<'py, PyAny>>,
    /// For a struct variant: the variant name the fields go under.
    variant: Option<&'static str>,
}

impl<'py> ser::Serializer for ToPython<'py> {
    type Ok = Out<'py>;
    type Error = Failure;
    type SerializeSeq = Seq<'py>;
    type SerializeTuple = Seq<'py>;
    type SerializeTupleStruct = Seq<'py>;
    type SerializeTupleVariant = Seq<'py>;
    type SerializeMap = Map<'py>;
    type SerializeStruct = Map<'py>;
    type SerializeStructVariant = Map<'py>;

    fn serialize_bool(self, v: bool) -> Result<Out<'py>, Failure> {
        Ok(Out::Number(Number::Bool(v)))
    }
    fn serialize_i8(self, v: i8) -> Result<Out<'py>, Failure> {
        self.serialize_i64(v.into())
    }
    fn serialize_i16(self, v: i16) -> Result<Out<'py>, Failure> {
        self.serialize_i64(v.into())
    }
    fn serialize_i32(self, v: i32) -> Result<Out<'py>, Failure> {
        self.serialize_i64(v.into())
    }
    fn serialize_i64(self, v: i64) -> Result<Out<'py>, Failure> {
        Ok(Out::Number(Number::I64(v)))
    }
    fn serialize_u8(self, v: u8) -> Result<Out<'py>, Failure> {
        self.serialize_u32(v.into())
    }
    fn serialize_u16(self, v: u16) -> Result<Out<'py>, Failure> {
        self.serialize_u32(v.into())
    }
    fn serialize_u32(self, v: u32) -> Result<Out<'py>, Failure> {
        Ok(Out::Number(Number::U32(v)))
    }
    fn serialize_u64(self, v: u64) -> Result<Out<'py>, Failure> {
        Ok(Out::Number(Number::U64(v)))
    }
    fn serialize_f32(self, v: f32) -> Result<Out<'py>, Failure> {
        self.serialize_f64(v.into())
    }
    fn serialize_f64(self, v: f64) -> Result<Out<'py>, Failure> {
        Ok(Out::Number(Number::F64(v)))
    }
    fn serialize_char(self, v: char) -> Result<Out<'py>, Failure> {
        self.serialize_str(&v.to_string())
    }
    fn serialize_str(self, v: &str) -> Result<Out<'py>, Failure> {
        Ok(Out::Object(
            pyo3::types::PyString::new(self.py, v).into_any(),
        ))
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<Out<'py>, Failure> {
        Ok(Out::Object(
            pyo3::types::PyBytes::new(self.py, v).into_any(),
        ))
    }
    fn serialize_none(self) -> Result<Out<'py>, Failure> {
        Ok(Out::Object(self.py.None().into_bound(self.py)))
    }
    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> Result<Out<'py>, Failure> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<Out<'py>, Failure> {
        self.serialize_none()
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<Out<'py>, Failure> {
        self.serialize_none()
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<Out<'py>, Failure> {
        self.serialize_str(variant)
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<Out<'py>, Failure> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<Out<'py>, Failure> {
        let py = self.py;
        let dict = PyDict::new(py);
        dict.set_item(variant, value.serialize(self)?.into_py(py)?)?;
        Ok(Out::Object(dict.into_any()))
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Seq<'py>, Failure> {
        Ok(Seq {
            py: self.py,
            items: Vec::with_capacity(len.unwrap_or(0)),
            tuple: false,
        })
    }
    fn serialize_tuple(self, len: usize) -> Result<Seq<'py>, Failure> {
        Ok(Seq {
            py: self.py,
            items: Vec::with_capacity(len),
            tuple: true,
        })
    }
    fn serialize_tuple_struct(self, _: &'static str, len: usize) -> Result<Seq<'py>, Failure> {
        self.serialize_tuple(len)
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        len: usize,
    ) -> Result<Seq<'py>, Failure> {
        self.serialize_tuple(len)
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Map<'py>, Failure> {
        Ok(Map {
            py: self.py,
            dict: PyDict::new(self.py),
            key: None,
            variant: None,
        })
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Map<'py>, Failure> {
        self.serialize_map(None)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Map<'py>, Failure> {
        let mut map = self.serialize_map(None)?;
        map.variant = Some(variant);
        Ok(map)
    }
}

impl<'py> Seq<'py> {
    fn push<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), Failure> {
        self.items.push(value.serialize(ToPython { py: self.py })?);
        Ok(())
    }

    fn finish(self) -> Result<Out<'py>, Failure> {
        if self.tuple {
            let objects: Vec<Bound<'py, PyAny>> = self
                .items
                .into_iter()
                .map(|x| x.into_py(self.py))
                .collect::<PyResult<_>>()?;
            return Ok(Out::Object(PyTuple::new(self.py, objects)?.into_any()));
        }
        Ok(Out::Object(sequence(self.py, self.items)?))
    }
}

macro_rules! seq_impl {
    ($trait:ident, $method:ident) => {
        impl<'py> ser::$trait for Seq<'py> {
            type Ok = Out<'py>;
            type Error = Failure;
            fn $method<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), Failure> {
                self.push(value)
            }
            fn end(self) -> Result<Out<'py>, Failure> {
                self.finish()
            }
        }
    };
}
seq_impl!(SerializeSeq, serialize_element);
seq_impl!(SerializeTuple, serialize_element);
seq_impl!(SerializeTupleStruct, serialize_field);
seq_impl!(SerializeTupleVariant, serialize_field);

impl<'py> Map<'py> {
    fn field<T: ?Sized + Serialize>(&mut self, key: &str, value: &T) -> Result<(), Failure> {
        let value = value
            .serialize(ToPython { py: self.py })?
            .into_py(self.py)?;
        self.dict.set_item(key, value)?;
        Ok(())
    }

    fn finish(self) -> Result<Out<'py>, Failure> {
        Ok(Out::Object(match self.variant {
            None => self.dict.into_any(),
            Some(variant) => {
                let outer = PyDict::new(self.py);
                outer.set_item(variant, self.dict)?;
                outer.into_any()
            }
        }))
    }
}

impl<'py> ser::SerializeMap for Map<'py> {
    type Ok = Out<'py>;
    type Error = Failure;
    fn serialize_key<T: ?Sized + Serialize>(&mut self, key: &T) -> Result<(), Failure> {
        self.key = Some(key.serialize(ToPython { py: self.py })?.into_py(self.py)?);
        Ok(())
    }
    fn serialize_value<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), Failure> {
        let key = self
            .key
            .take()
            .ok_or_else(|| <Failure as ser::Error>::custom("a map value without its key"))?;
        let value = value
            .serialize(ToPython { py: self.py })?
            .into_py(self.py)?;
        self.dict.set_item(key, value)?;
        Ok(())
    }
    fn end(self) -> Result<Out<'py>, Failure> {
        self.finish()
    }
}

impl<'py> ser::SerializeStruct for Map<'py> {
    type Ok = Out<'py>;
    type Error = Failure;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Failure> {
        self.field(key, value)
    }
    fn end(self) -> Result<Out<'py>, Failure> {
        self.finish()
    }
}

impl<'py> ser::SerializeStructVariant for Map<'py> {
    type Ok = Out<'py>;
    type Error = Failure;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Failure> {
        self.field(key, value)
    }
    fn end(self) -> Result<Out<'py>, Failure> {
        self.finish()
    }
}
