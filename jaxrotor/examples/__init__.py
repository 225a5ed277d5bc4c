"""Shipped example models (each module builds a ``jaxrotor.model.Model``)."""
