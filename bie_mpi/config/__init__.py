"""The case: its schema (every key, default and allowed range once), validation with one-line
messages, case files and overrides, and one case builder for code and tests.
"""
from .builder import SILENT, build_case, friction_strength
from .loading import apply_override, dump, load_case, override, override_items
from .schema import AUTO, CONTACT, MAX_N_FRONT, REQUIRED, SCHEMA, SEED_MATERIAL, CaseError, default, defaults
from .validate import (ESTIMATE_VERSION, REFINE_FACTOR, auto_harmonics, doubled_harmonics, lift_case, lift_n_front, lifted_orders,
                       refined_case,
                       refined_closure_from, refined_n_front, validate)

__all__ = ["AUTO", "CONTACT", "MAX_N_FRONT", "REQUIRED", "SCHEMA", "SEED_MATERIAL", "SILENT", "CaseError",
           "apply_override", "build_case", "default", "defaults", "dump", "friction_strength",
           "load_case", "override", "override_items", "validate", "ESTIMATE_VERSION", "REFINE_FACTOR", "auto_harmonics", "doubled_harmonics", "lift_case", "lift_n_front", "lifted_orders", "refined_case", "refined_closure_from",
           "refined_n_front"]
