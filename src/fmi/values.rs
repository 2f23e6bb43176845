//! The variable store: one `f64` per value reference.

/// A symbolic value reference (the enum that [`declare_variables!`](crate::declare_variables)
/// generates).
pub trait VarId: Copy {
    fn index(self) -> usize;
}

/// Every variable's current value, indexed by value reference. Integers, enumerations and
/// booleans are stored as exact `f64`s.
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    data: Vec<f64>,
}

impl Values {
    /// The store with each variable's start value (0 where it has none).
    pub fn from_start(decls: &[super::model::VarDecl]) -> Self {
        Self {
            data: decls.iter().map(|d| d.start.unwrap_or(0.0)).collect(),
        }
    }

    #[inline]
    pub fn get<V: VarId>(&self, v: V) -> f64 {
        self.data[v.index()]
    }

    #[inline]
    pub fn set<V: VarId>(&mut self, v: V, x: f64) {
        self.data[v.index()] = x;
    }

    /// A boolean variable (stored as 0 or 1).
    #[inline]
    pub fn get_bool<V: VarId>(&self, v: V) -> bool {
        self.data[v.index()] != 0.0
    }

    #[inline]
    pub fn set_bool<V: VarId>(&mut self, v: V, x: bool) {
        self.data[v.index()] = if x { 1.0 } else { 0.0 };
    }

    /// An integer or enumeration variable.
    #[inline]
    pub fn get_int<V: VarId>(&self, v: V) -> i32 {
        self.data[v.index()] as i32
    }

    /// Values of `N` consecutive variables starting at `first` (e.g. `q[1]`, `q[2]`).
    #[inline]
    pub fn get_array<V: VarId, const N: usize>(&self, first: V) -> [f64; N] {
        let i = first.index();
        let mut out = [0.0; N];
        out.copy_from_slice(&self.data[i..i + N]);
        out
    }

    /// Sets `N` consecutive variables starting at `first`.
    #[inline]
    pub fn set_array<V: VarId, const N: usize>(&mut self, first: V, x: &[f64; N]) {
        let i = first.index();
        self.data[i..i + N].copy_from_slice(x);
    }

    /// By raw value reference (the layer's view).
    #[inline]
    pub fn raw(&self, vr: usize) -> f64 {
        self.data[vr]
    }

    #[inline]
    pub fn set_raw(&mut self, vr: usize, x: f64) {
        self.data[vr] = x;
    }

    pub fn len(&self) -> usize {
        self.data.len()
    }

    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.data
    }
}
