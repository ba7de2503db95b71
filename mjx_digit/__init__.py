"""mjx_digit: batched ARS training of linear walking policies for a Digit-class biped in MJX."""

__version__ = "0.1.0"
