//! Scope-bound destruction for helpers that create short-lived objects.
//!
//! Objects are destroyed explicitly with their context ([`Destroy`]). In functions
//! that create several of them, wrapping each in [`Scoped`] destroys whatever was
//! created so far on every exit path, early `?` returns included.

use std::ops::{Deref, DerefMut};

use super::Context;

/// An object destroyed with the context that created it.
pub trait Destroy {
    /// Destroys the object.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    unsafe fn destroy(self, ctx: &Context);
}

impl<T: Destroy> Destroy for Vec<T> {
    unsafe fn destroy(self, ctx: &Context) {
        for item in self.into_iter().rev() {
            // SAFETY: guaranteed by the caller.
            unsafe { item.destroy(ctx) };
        }
    }
}

impl<T: Destroy> Destroy for Option<T> {
    unsafe fn destroy(self, ctx: &Context) {
        if let Some(item) = self {
            // SAFETY: guaranteed by the caller.
            unsafe { item.destroy(ctx) };
        }
    }
}

/// Destroys the wrapped object when dropped.
pub struct Scoped<'a, T: Destroy> {
    ctx: &'a Context,
    value: Option<T>,
}

impl<'a, T: Destroy> Scoped<'a, T> {
    /// Takes ownership of `value` until the end of the scope.
    ///
    /// # Safety
    /// Every submission that uses `value` must be waited for before the scope
    /// ends, early returns and panics included (as the crate's own helpers do:
    /// `Submitter::run` waits).
    pub unsafe fn new(ctx: &'a Context, value: T) -> Self {
        Self {
            ctx,
            value: Some(value),
        }
    }

    /// Keeps the object beyond the scope: the caller destroys it.
    pub fn into_inner(mut this: Self) -> T {
        this.value.take().expect("present until drop")
    }
}

impl<T: Destroy> Deref for Scoped<'_, T> {
    type Target = T;
    fn deref(&self) -> &T {
        self.value.as_ref().expect("present until drop")
    }
}

impl<T: Destroy> DerefMut for Scoped<'_, T> {
    fn deref_mut(&mut self) -> &mut T {
        self.value.as_mut().expect("present until drop")
    }
}

impl<T: Destroy> Drop for Scoped<'_, T> {
    fn drop(&mut self) {
        if let Some(value) = self.value.take() {
            // SAFETY: promised by whoever made the guard (`Scoped::new`;
            // `Context::scoped` is crate-internal and used only by helpers that
            // wait for every submission they make, or never submit).
            unsafe { value.destroy(self.ctx) };
        }
    }
}

/// Implements [`Destroy`] for types with an inherent `destroy(self, &Context)`.
macro_rules! impl_destroy {
    ($($ty:ty),* $(,)?) => {
        $( impl $crate::gpu::Destroy for $ty {
            unsafe fn destroy(self, ctx: &$crate::gpu::Context) {
                #[allow(unused_unsafe)] // some types' own destroy is safe
                // SAFETY: guaranteed by the caller.
                unsafe { <$ty>::destroy(self, ctx) }
            }
        } )*
    };
}
pub(crate) use impl_destroy;

impl_destroy!(
    super::Buffer,
    super::Image,
    super::Submitter,
    super::GpuTimer,
    super::FragmentCounter,
    super::RenderTarget,
);

impl Context {
    /// Wraps `value` so that it is destroyed at the end of the caller's scope.
    pub(crate) fn scoped<T: Destroy>(&self, value: T) -> Scoped<'_, T> {
        // SAFETY: the crate's helpers wait for every submission they make before
        // their scope ends.
        unsafe { Scoped::new(self, value) }
    }
}
