# Copyright 2026 crawler_ros maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The nodes' parameters: declared from the core's schema, checked, and read as settings.

A node declares the schema's parameters of its groups (`prefixes`), with their ranges.
A change is checked value by value (types, ranges) and then as a whole (`check_params`:
the stroke and friction must build); a rejected change keeps the old values and returns
the reason. A node's settings are a frozen dataclass of its own, `Settings.of(params)`,
made at start and after each accepted change (`self.settings`): the node reads that, not
its parameters one by one.
"""

import math
from typing import ClassVar, Iterable, Optional

from crawler_ros.core import params as schema
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException


def _reason(error) -> str:
    """Keep the useful part of rclpy's message (it repeats the name and the value)."""
    text = str(error)
    if 'Reason: ' in text:
        text = text.split('Reason: ', 1)[1]
    return text.rsplit(': ', 1)[0] if text.count(': ') else text


def descriptor(spec: schema.Spec, read_only: bool = False) -> ParameterDescriptor:
    """
    Describe a parameter: the spec's description and (closed) range.

    Args:
        spec: the parameter's spec.
        read_only: read only, whatever the spec says.

    Returns:
        The descriptor rclpy declares it with.
    """
    text = spec.description
    if spec.choices:
        text += f' (one of {", ".join(spec.choices)})'
    desc = ParameterDescriptor(description=text, read_only=spec.read_only or read_only)
    if isinstance(spec.default, bool):
        return desc
    if isinstance(spec.default, float) and spec.low is not None:
        high = spec.high if spec.high is not None else math.inf
        desc.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                        to_value=high)]
    elif isinstance(spec.default, int) and spec.low is not None:
        desc.integer_range = [IntegerRange(from_value=int(spec.low),
                                           to_value=int(spec.high), step=1)]
    return desc


class ParameterMixin:
    """
    Declares the schema's parameters with `prefixes` and validates every change.

    `Settings` (a class with `of(params) -> settings`, or None) is made into
    `self.settings` at start and after each accepted change, before
    `on_parameters_applied`. A node that cannot start raises `cannot_start(...)`:
    `start_error` (SystemExit by default: one line, exit 2) naming the parameter, once the
    half-made node is destroyed.
    """

    Settings: ClassVar[Optional[type]] = None
    start_error: ClassVar[type] = SystemExit

    def declare_crawler_parameters(self, prefixes: Iterable[str], read_only: bool = False,
                                   fixed: Iterable[str] = ()) -> None:
        """
        Declare the parameters of the groups `prefixes`; check them; make the settings.

        Args:
            prefixes: the parameter groups ('body', 'friction', ...).
            read_only: declare them read only (chosen once, at start).
            fixed: groups among `prefixes` declared read only whatever `read_only` says.
        """
        fixed = tuple(fixed)
        self._crawler_names = [n for n in schema.SPECS if n.split('.')[0] in prefixes]
        for name in self._crawler_names:
            spec = schema.SPECS[name]
            frozen = read_only or name.split('.')[0] in fixed
            try:
                self.declare_parameter(name, spec.default, descriptor(spec, frozen))
            except (InvalidParameterTypeException, InvalidParameterValueException) as error:
                raise self.cannot_start(f'{self.get_name()}: invalid parameter {name}: '
                                        f'{self._refusal(name, error)}') from None
        current = self.crawler_params()
        try:
            self.check_params(current)
        except schema.ParamError as error:
            raise self.cannot_start(f'{self.get_name()}: invalid parameters: {error}') from None
        self.settings = self.Settings.of(current) if self.Settings else None
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._applied)

    def cannot_start(self, message: str) -> SystemExit:
        """
        Destroy this node and return the start_error to raise.

        In a process that goes on (composed, or a test), a half-made node would keep its
        writers on the graph.
        """
        self.destroy_node()
        return self.start_error(message)

    def _refusal(self, name: str, error: Exception) -> str:
        """Say why rclpy refused a start value: the schema's words if it names them."""
        # rclpy's Node keeps the start values it was given; it has no public getter
        given = self._parameter_overrides.get(name)
        if given is not None:
            value = given.value
            try:
                schema.check_value(name, value.tolist() if hasattr(value, 'tolist') else value)
            except schema.ParamError as refusal:
                return str(refusal)
        return _reason(error)

    def crawler_params(self) -> dict:
        """Return the defaults with this node's parameters as they are now."""
        values = dict(schema.DEFAULTS)
        for name in self._crawler_names:
            value = self.get_parameter(name).value
            values[name] = list(value) if isinstance(value, (list, tuple)) or (
                hasattr(value, 'tolist')) else value
        return values

    def check_params(self, params: dict) -> None:
        """Check the parameters as a whole (default: those of the node resolve)."""
        schema.resolve({k: params[k] for k in self._crawler_names})

    def _validate(self, parameters):
        proposed = self.crawler_params()
        try:
            for parameter in parameters:
                if parameter.name in proposed:
                    value = parameter.value
                    if hasattr(value, 'tolist'):
                        value = value.tolist()
                    proposed[parameter.name] = schema.check_value(parameter.name, value)
            self.check_params(proposed)
        except schema.ParamError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _applied(self, parameters):
        if any(p.name in self._crawler_names for p in parameters):
            params = self.crawler_params()
            if self.Settings:
                self.settings = self.Settings.of(params)
            self.on_parameters_applied(params)

    def on_parameters_applied(self, params: dict) -> None:
        """React to an accepted change (after `self.settings` is remade); nothing by default."""
