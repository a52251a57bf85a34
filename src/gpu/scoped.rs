//! Scope-bound destruction for helpers that create short-lived objects.
//!
//! Objects are destroyed explicitly with their context ([`Destroy`]). In functions
//! that create several of them, wrapping each in [`Scoped`] destroys whatever was
//! created so far on every exit path, early `?` returns included.

use std::ops::{Deref, DerefMut};

use super::Context;

/// An object destroyed with the context that created it.
pub trait Destroy {
    /// Destroys the object. The GPU must be done with it.
    fn destroy(self, ctx: &Context);
}

impl<T: Destroy> Destroy for Vec<T> {
    fn destroy(self, ctx: &Context) {
        for item in self.into_iter().rev() {
            item.destroy(ctx);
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
    pub fn new(ctx: &'a Context, value: T) -> Self {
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
            value.destroy(self.ctx);
        }
    }
}

/// Implements [`Destroy`] for types with an inherent `destroy(self, &Context)`.
macro_rules! impl_destroy {
    ($($ty:ty),* $(,)?) => {
        $( impl $crate::gpu::Destroy for $ty {
            fn destroy(self, ctx: &$crate::gpu::Context) {
                <$ty>::destroy(self, ctx)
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
    super::RenderTarget,
);

impl Context {
    /// Wraps `value` so that it is destroyed at the end of the caller's scope.
    pub fn scoped<T: Destroy>(&self, value: T) -> Scoped<'_, T> {
        Scoped::new(self, value)
    }
}
