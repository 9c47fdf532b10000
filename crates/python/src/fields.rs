//! The one way a class exposes plain fields: `pymethods_with_getters!`
//! writes a read-only getter for each field named once with its type and
//! its doc, so that a class's field list is not a row of look-alike
//! methods.

/// A `#[pymethods]` block for `$class` whose first methods are getters of
/// fields of `self.<field>`: each `/// doc` `name: Type,` reads
/// `self.<field>.name` (a `Copy` value); the methods after them are the
/// class's other methods.
macro_rules! pymethods_with_getters {
    (
        impl $class:ident {
            getters($field:ident) {
                $( $(#[doc = $doc:literal])* $name:ident: $t:ty, )*
            }
            $($methods:tt)*
        }
    ) => {
        #[pymethods]
        impl $class {
            $(
                $(#[doc = $doc])*
                #[getter]
                #[allow(non_snake_case)]
                fn $name(&self) -> $t {
                    self.$field.$name
                }
            )*
            $($methods)*
        }
    };
}
