//! The list of model kinds: **the one entry** a new kind adds (besides its own file).
//!
//! Each line is `Variant "name" Family path::to::TheKind;`, where `TheKind` implements
//! [`Kind`](crate::fitting::Kind) in the kind's own file. The list is handed to a macro, twice:
//! [`fitting`](crate::fitting) turns it into the [`ModelKind`](crate::fitting::ModelKind) enum
//! (names, families, `ALL`), which mentions no implementation, and
//! [`registry`](crate::registry) turns it into the exhaustive `match`es that dispatch `fit`,
//! `load` and settings on a kind. So the vocabulary module stays a leaf, and nothing about a kind
//! can be forgotten in one place while present in another.

/// Calls `$then! { ... }` with every kind (see the module documentation).
macro_rules! with_every_kind {
    ($then:ident) => {
        $then! {
            /// Reflectance sharing, one BRDF: an RBF over `(u, v, w)`.
            Homogeneous "homogeneous" Sharing crate::sharing::plain::HomogeneousKind;
            /// Reflectance sharing, spatially varying: an RBF over `(x, y, u, v, w)`.
            Spatial "spatial" Sharing crate::sharing::plain::SpatialKind;
            /// An albedo map times a smooth spatial RBF.
            Albedo "albedo" Sharing crate::sharing::albedo::AlbedoKind;
            /// Dichromatic: diffuse albedo × per-channel RBF + a scalar specular RBF.
            Dichromatic "dichromatic" Sharing crate::sharing::dichromatic::DichromaticKind;
            /// Photographs of real objects: a per-point diffuse albedo, a shared RBF over `(u, v, w)`
            /// for the rest, a light-independent term, cast shadows.
            DiffuseBase "diffuse-base" Sharing crate::sharing::diffuse_base::DiffuseBaseKind;
            /// A parametric lobe fitted first, diffuse-base on what it leaves.
            Hybrid "hybrid" Combinator crate::sharing::hybrid::HybridKind;
            /// One input image: Lambertian albedo + a 4-D specular RBF over `(x, y, u, v)`.
            SingleImage "single-image" Sharing crate::sharing::single_image::SingleImageKind;
            /// A label map with one model per region.
            Regions "regions" Combinator crate::sharing::regions::RegionsKind;
            /// Baseline: per-point Lambertian albedo.
            Lambertian "lambertian" Baseline crate::baselines::lambertian::LambertianKind;
            /// Baseline: isotropic Ward.
            Ward "ward" Baseline crate::baselines::analytic::WardKind;
            /// Baseline: Cook–Torrance (Beckmann, Schlick).
            CookTorrance "cook-torrance" Baseline crate::baselines::analytic::CookTorranceKind;
            /// Baseline: isotropic Lafortune with N lobes.
            Lafortune "lafortune" Baseline crate::baselines::lafortune::LafortuneKind;
            /// Baseline: per-point angular interpolation of the point's own samples.
            NoSharing "no-sharing" Baseline crate::baselines::no_sharing::NoSharingKind;
        }
    };
}

pub(crate) use with_every_kind;
