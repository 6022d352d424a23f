"""Vulkan instance, physical-device choice, queue and the validation messenger.

`Device` owns the instance, the debug messenger, the logical device and one command pool;
every other GPU object takes a `Device` and is destroyed before it.

Environment:
- ``VKRENDER_DEVICE``: index or case-insensitive substring of the device name to use
  (default: the first CPU device, i.e. lavapipe, else the first device).
- ``VKRENDER_VALIDATION``: ``1`` turns on the Khronos validation layer with synchronisation
  validation; ``0`` (default) leaves it off.
- ``VKRENDER_KEEP_HOST_HEAP``: ``0`` leaves glibc's heap trimming and arenas as they are
  when a CPU device opens (default ``1``: keep freed memory in one arena, see `host_heap`).
- ``VKRENDER_FLOAT_FILTERING``: ``0`` leaves lavapipe's 8-bit fixed-point texture filtering
  on (default ``1``: its float path, which filters as the specification does, see
  `filter_precision`).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, TypeVar

from ..errors import ClosedError, NoDeviceError, ValidationError
from . import filter_precision, host_heap
from ._vk import API_VERSION, ffi, vk
from .ownership import Owner

VALIDATION_LAYER = "VK_LAYER_KHRONOS_validation"
_SYNC_VALIDATION = 4  # VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT
_CUSTOM_BORDER = "VK_EXT_custom_border_color"  # textures: any RGBA border colour
# Texture uploads: the GPU reads a numpy array's own pages (vkrender.gpu.host_memory).
_HOST_MEMORY = "VK_EXT_external_memory_host"


class Closable(Protocol):
    def close(self) -> None: ...


C = TypeVar("C", bound=Closable)

# The bindings hold one process-wide debug callback; it forwards to every live Device
# and to PROCESS_LOG, which the test-suite checks after every test.
_SINKS: list[Callable[[int, str], None]] = []


def _debug_callback(severity: int, types: int, data: Any, user: Any) -> int:
    text = ffi.string(data.pMessage).decode("utf-8", errors="replace")
    PROCESS_LOG.messages.append(text)
    for sink in list(_SINKS):
        sink(severity, text)
    return 0


@dataclass(frozen=True)
class DeviceInfo:
    """What the chosen physical device is, for reports and benchmarks."""

    name: str
    driver_name: str
    driver_info: str
    api_version: str
    device_type: str
    timestamp_period_ns: float


@dataclass
class ValidationLog:
    """Messages the validation layer printed; tests fail on any."""

    messages: list[str] = field(default_factory=list)

    def take(self) -> list[str]:
        out, self.messages = self.messages, []
        return out


PROCESS_LOG = ValidationLog()


def _env_validation() -> bool:
    return os.environ.get("VKRENDER_VALIDATION", "0").strip() not in ("", "0", "false", "no")


_DEVICE_TYPES = {
    vk.VK_PHYSICAL_DEVICE_TYPE_OTHER: "other",
    vk.VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: "integrated-gpu",
    vk.VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: "discrete-gpu",
    vk.VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: "virtual-gpu",
    vk.VK_PHYSICAL_DEVICE_TYPE_CPU: "cpu",
}


def _no_device_message() -> str:
    return (
        "no Vulkan device found: install the Debian package mesa-vulkan-drivers "
        "(lavapipe, the CPU Vulkan driver), or check VK_ICD_FILENAMES / "
        "VK_DRIVER_FILES if they are set"
    )


def _create_instance(validation: bool) -> object:
    """The Vulkan instance, with the validation layer (synchronisation validation on) and
    debug utils when ``validation``."""
    layers: list[str] = []
    extensions: list[str] = []
    next_chain = None
    if validation:
        available = {p.layerName for p in vk.vkEnumerateInstanceLayerProperties()}
        if VALIDATION_LAYER not in available:
            raise NoDeviceError(
                f"validation was requested but {VALIDATION_LAYER} is not installed: "
                "install the Debian package vulkan-validationlayers"
            )
        layers.append(VALIDATION_LAYER)
        extensions.append(vk.VK_EXT_DEBUG_UTILS_EXTENSION_NAME)
        next_chain = vk.VkValidationFeaturesEXT(
            enabledValidationFeatureCount=1,
            pEnabledValidationFeatures=[_SYNC_VALIDATION],
        )
    app = vk.VkApplicationInfo(
        pApplicationName="vkrender",
        applicationVersion=1,
        pEngineName="vkrender",
        engineVersion=1,
        apiVersion=API_VERSION,
    )
    info = vk.VkInstanceCreateInfo(
        pNext=next_chain,
        pApplicationInfo=app,
        enabledLayerCount=len(layers),
        ppEnabledLayerNames=layers or None,
        enabledExtensionCount=len(extensions),
        ppEnabledExtensionNames=extensions or None,
    )
    try:
        return vk.vkCreateInstance(info, None)
    except vk.VkErrorIncompatibleDriver as exc:
        raise NoDeviceError(_no_device_message()) from exc


def _query_features(pd: object, extensions: set[str]) -> tuple[dict[str, bool], Any]:
    """The optional features this project uses, whether each is present, and the core
    1.0 features (some enabled as they are)."""
    v11 = vk.VkPhysicalDeviceVulkan11Features()
    v12 = vk.VkPhysicalDeviceVulkan12Features(pNext=v11)
    v13 = vk.VkPhysicalDeviceVulkan13Features(pNext=v12)
    query = vk.VkPhysicalDeviceFeatures2(pNext=v13)
    vk.vkGetPhysicalDeviceFeatures2(pd, query)
    base = query.features
    features = {
        "geometryShader": bool(base.geometryShader),
        "imageCubeArray": bool(base.imageCubeArray),
        "multiview": bool(v11.multiview),
        "shaderOutputLayer": bool(v12.shaderOutputLayer),
        "samplerFilterMinmax": bool(v12.samplerFilterMinmax),
        "hostQueryReset": bool(v12.hostQueryReset),
        "synchronization2": bool(v13.synchronization2),
        "shaderStorageImageWriteWithoutFormat": bool(base.shaderStorageImageWriteWithoutFormat),
        "multiDrawIndirect": bool(base.multiDrawIndirect),
        "drawIndirectFirstInstance": bool(base.drawIndirectFirstInstance),
        # Textures (vkrender.gpu.samplers): anisotropic filtering, mirror-clamp wrapping,
        # border colours beyond Vulkan's three (VK_EXT_custom_border_color).
        "samplerAnisotropy": bool(base.samplerAnisotropy),
        "samplerMirrorClampToEdge": bool(v12.samplerMirrorClampToEdge),
        "customBorderColor": False,
        # Transparency: blend the linear target, leave the display colour unwritten.
        "independentBlend": bool(base.independentBlend),
        # Planar mirrors and water: the reflected view clipped to one side of the plane.
        "shaderClipDistance": bool(base.shaderClipDistance),
        # Points wider than one pixel (vkrender.techniques.strokes).
        "largePoints": bool(base.largePoints),
    }
    if _CUSTOM_BORDER in extensions:
        border = vk.VkPhysicalDeviceCustomBorderColorFeaturesEXT()
        vk.vkGetPhysicalDeviceFeatures2(pd, vk.VkPhysicalDeviceFeatures2(pNext=border))
        features["customBorderColor"] = bool(
            border.customBorderColors and border.customBorderColorWithoutFormat
        )
    return features, base


def _enabled_features(f: dict[str, bool], base: Any) -> object:
    """The VkPhysicalDeviceFeatures2 chain enabling the features ``f`` says are present."""
    en11 = vk.VkPhysicalDeviceVulkan11Features(multiview=f["multiview"])
    en_border = (
        vk.VkPhysicalDeviceCustomBorderColorFeaturesEXT(
            pNext=en11, customBorderColors=True, customBorderColorWithoutFormat=True
        )
        if f["customBorderColor"]
        else en11
    )
    en12 = vk.VkPhysicalDeviceVulkan12Features(
        pNext=en_border,
        samplerMirrorClampToEdge=f["samplerMirrorClampToEdge"],
        shaderOutputLayer=f["shaderOutputLayer"],
        samplerFilterMinmax=f["samplerFilterMinmax"],
        hostQueryReset=f["hostQueryReset"],
    )
    en13 = vk.VkPhysicalDeviceVulkan13Features(pNext=en12, synchronization2=f["synchronization2"])
    base_en = vk.VkPhysicalDeviceFeatures(
        geometryShader=f["geometryShader"],
        imageCubeArray=f["imageCubeArray"],
        samplerAnisotropy=f["samplerAnisotropy"],
        independentBlend=f["independentBlend"],
        shaderClipDistance=f["shaderClipDistance"],
        largePoints=f["largePoints"],
        fillModeNonSolid=bool(base.fillModeNonSolid),
        vertexPipelineStoresAndAtomics=bool(base.vertexPipelineStoresAndAtomics),
        fragmentStoresAndAtomics=bool(base.fragmentStoresAndAtomics),
        shaderStorageImageWriteWithoutFormat=f["shaderStorageImageWriteWithoutFormat"],
        multiDrawIndirect=f["multiDrawIndirect"],
        drawIndirectFirstInstance=f["drawIndirectFirstInstance"],
    )
    return vk.VkPhysicalDeviceFeatures2(pNext=en13, features=base_en)


class Device(Owner):
    """Instance + logical device + graphics/compute queue, closed in reverse order.

    ``select`` picks the physical device (see module doc); ``validation`` overrides
    ``VKRENDER_VALIDATION``. It owns (`Owner`) the instance, the messenger, the logical
    device, its command pool and the objects it `shared`, released newest first.
    """

    def __init__(self, select: str | int | None = None, validation: bool | None = None) -> None:
        self.validation = _env_validation() if validation is None else validation
        self.log = ValidationLog()
        self.device: Any = None
        self._shared: dict[str, Closable] = {}
        self.float_filtering = filter_precision.prefer_float_filtering()
        self.instance = _create_instance(self.validation)
        instance = self.instance
        self.defer(lambda: vk.vkDestroyInstance(instance, None))
        if self.validation:
            self._watch_messages()
        self.physical_device = self._choose(select)
        self._create_device()
        self._read_properties()

    # -- creation -------------------------------------------------------------------------
    def _watch_messages(self) -> None:
        """Forward the validation layer's messages to this device's log, through a debug
        messenger of the instance (destroyed before it)."""
        instance, sink = self.instance, self._on_message
        _SINKS.append(sink)
        self.defer(lambda: _SINKS.remove(sink))
        create = vk.vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT")
        destroy = vk.vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT")
        info = vk.VkDebugUtilsMessengerCreateInfoEXT(
            messageSeverity=vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT
            | vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT,
            messageType=vk.VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT
            | vk.VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT
            | vk.VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT,
            pfnUserCallback=_debug_callback,
        )
        messenger = create(instance, info, None)
        self.defer(lambda: destroy(instance, messenger, None))

    def _choose(self, select: str | int | None) -> object:
        try:
            devices = list(vk.vkEnumeratePhysicalDevices(self.instance))
        except vk.VkErrorInitializationFailed as exc:
            raise NoDeviceError(_no_device_message()) from exc
        if not devices:
            raise NoDeviceError(_no_device_message())
        props = [vk.vkGetPhysicalDeviceProperties(d) for d in devices]
        names = [p.deviceName for p in props]
        select = os.environ.get("VKRENDER_DEVICE") if select is None else select
        if select is None or str(select).strip() == "":
            for dev, p in zip(devices, props, strict=True):
                if p.deviceType == vk.VK_PHYSICAL_DEVICE_TYPE_CPU:
                    return dev
            return devices[0]
        text = str(select).strip()
        if text.isdigit():
            index = int(text)
            if index < len(devices):
                return devices[index]
        else:
            for dev, name in zip(devices, names, strict=True):
                if text.lower() in name.lower():
                    return dev
        raise NoDeviceError(
            f"VKRENDER_DEVICE={text!r} matches no Vulkan device; "
            f"available: {', '.join(f'{i}: {n}' for i, n in enumerate(names))}"
        )

    def _create_device(self) -> None:
        """The logical device with the features and extensions present, its queue and
        command pool (each destroyed before what it was made from)."""
        pd = self.physical_device
        families = vk.vkGetPhysicalDeviceQueueFamilyProperties(pd)
        want = vk.VK_QUEUE_GRAPHICS_BIT | vk.VK_QUEUE_COMPUTE_BIT
        family = next((i for i, f in enumerate(families) if f.queueFlags & want == want), None)
        if family is None:
            raise NoDeviceError("the chosen Vulkan device has no graphics+compute queue")
        self.queue_family = family
        extensions = {e.extensionName for e in vk.vkEnumerateDeviceExtensionProperties(pd, None)}
        self.features, base = _query_features(pd, extensions)
        # VK_EXT_external_memory_host has no feature struct; its one limit is the alignment
        # of an imported pointer and size (0: not available).
        self.host_import_alignment = 0
        if _HOST_MEMORY in extensions:
            host = vk.VkPhysicalDeviceExternalMemoryHostPropertiesEXT()
            vk.vkGetPhysicalDeviceProperties2(pd, vk.VkPhysicalDeviceProperties2(pNext=host))
            self.host_import_alignment = int(host.minImportedHostPointerAlignment)
        queue_info = vk.VkDeviceQueueCreateInfo(
            queueFamilyIndex=family, queueCount=1, pQueuePriorities=[1.0]
        )
        device_extensions = [_CUSTOM_BORDER] if self.features["customBorderColor"] else []
        if self.host_import_alignment:
            device_extensions.append(_HOST_MEMORY)
        info = vk.VkDeviceCreateInfo(
            pNext=_enabled_features(self.features, base),
            queueCreateInfoCount=1,
            pQueueCreateInfos=[queue_info],
            enabledExtensionCount=len(device_extensions),
            ppEnabledExtensionNames=device_extensions or None,
        )
        device = self.device = vk.vkCreateDevice(pd, info, None)
        self.defer(self._destroy_device)
        self.queue = vk.vkGetDeviceQueue(device, family, 0)
        self.host_pointer_properties: Any = (
            vk.vkGetDeviceProcAddr(device, "vkGetMemoryHostPointerPropertiesEXT")
            if self.host_import_alignment
            else None
        )
        pool = self.command_pool = vk.vkCreateCommandPool(
            device,
            vk.VkCommandPoolCreateInfo(
                flags=vk.VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT, queueFamilyIndex=family
            ),
            None,
        )
        self.defer(lambda: vk.vkDestroyCommandPool(device, pool, None))

    def _destroy_device(self) -> None:
        """vkDestroyDevice; from here on `closed` is true and no wrapper calls Vulkan."""
        device, self.device = self.device, None
        vk.vkDestroyDevice(device, None)

    def _read_properties(self) -> None:
        """What reports, limits checks and the host-heap policy read of the device."""
        pd = self.physical_device
        props = vk.vkGetPhysicalDeviceProperties(pd)
        # cffi's nested struct points into `props` without keeping it alive: hold both, or
        # self.limits reads freed memory once `props` is collected.
        self._properties = props
        self.limits = props.limits
        drv = vk.VkPhysicalDeviceDriverProperties()
        vk.vkGetPhysicalDeviceProperties2(pd, vk.VkPhysicalDeviceProperties2(pNext=drv))
        v = props.apiVersion
        self.info = DeviceInfo(
            name=props.deviceName,
            driver_name=ffi.string(drv.driverName).decode(),
            driver_info=ffi.string(drv.driverInfo).decode(),
            api_version=f"{v >> 22}.{(v >> 12) & 0x3FF}.{v & 0xFFF}",
            device_type=_DEVICE_TYPES.get(props.deviceType, "unknown"),
            timestamp_period_ns=float(props.limits.timestampPeriod),
        )
        self.memory_properties = vk.vkGetPhysicalDeviceMemoryProperties(pd)
        mp = self.memory_properties
        # What one render may allocate (vkrender.limits checks against these first).
        self.heap_bytes = max(int(mp.memoryHeaps[i].size) for i in range(mp.memoryHeapCount))
        maintenance3 = vk.VkPhysicalDeviceMaintenance3Properties()
        vk.vkGetPhysicalDeviceProperties2(pd, vk.VkPhysicalDeviceProperties2(pNext=maintenance3))
        self.max_allocation_bytes = int(maintenance3.maxMemoryAllocationSize)
        # A CPU driver's per-draw vertex buffers would page-fault afresh every frame.
        self.host_heap_kept = (
            props.deviceType == vk.VK_PHYSICAL_DEVICE_TYPE_CPU
            and host_heap.wanted()
            and host_heap.keep_freed_memory()
        )

    # -- services -------------------------------------------------------------------------
    @property
    def closed(self) -> bool:
        """Whether the logical device is gone (`close` ran, or the constructor failed): no
        Vulkan call may follow. While `close` releases the shared objects and the pool it
        is still open, so they destroy their handles."""
        return self.device is None

    def check_open(self) -> None:
        """Raise ClosedError once the device is closed: every wrapper calls this before its
        first Vulkan call, since a destroyed handle would crash the process, not raise."""
        if self.device is None:
            raise ClosedError(
                "the Vulkan device is closed (Device.close() or its Renderer's close() ran); "
                "create a new Renderer or Device"
            )

    def undo(
        self, destroy: Callable[[Any, Any, Any], object], handle: object
    ) -> Callable[[], None]:
        """The undo step of ``handle``, for `Owner.defer` right after it is made:
        ``destroy(device, handle, None)`` (``vk.vkDestroyBuffer`` and the like)."""
        device = self.device
        return self.while_open(lambda: destroy(device, handle, None))

    def while_open(self, step: Callable[[], object]) -> Callable[[], None]:
        """``step`` as an undo step that does nothing once this device is closed: the device
        took its objects with it, and a call on a destroyed device would crash the process."""

        def run() -> None:
            if self.device is not None:
                step()

        return run

    def _on_message(self, severity: int, text: str) -> None:
        self.log.messages.append(text)

    def check_validation(self) -> None:
        """Raise ValidationError with every message the layer printed since the last check."""
        messages = self.log.take()
        if messages:
            raise ValidationError(f"{len(messages)} validation message(s):\n" + "\n".join(messages))

    def memory_type(self, type_bits: int, flags: int) -> int:
        """Index of the first memory type allowed by ``type_bits`` that has all of ``flags``."""
        self.check_open()
        mp = self.memory_properties
        for i in range(mp.memoryTypeCount):
            if type_bits & (1 << i) and mp.memoryTypes[i].propertyFlags & flags == flags:
                return i
        raise NoDeviceError(f"no Vulkan memory type with flags {flags:#x} on {self.info.name}")

    def format_features(self, fmt: int) -> int:
        """Optimal-tiling format feature bits of ``fmt`` on this device."""
        self.check_open()
        return vk.vkGetPhysicalDeviceFormatProperties(
            self.physical_device, fmt
        ).optimalTilingFeatures

    def shared(self, key: str, build: Callable[[], C]) -> C:
        """The one object of ``key`` that every user of this device shares (e.g. compute
        pipelines that each texture upload needs): made by ``build`` on first use and
        closed, last made first, when the device closes."""
        self.check_open()
        if key not in self._shared:
            self._shared[key] = self.own(build())
        return self._shared[key]  # type: ignore[return-value]

    def wait_idle(self) -> None:
        if self.device is not None:
            vk.vkDeviceWaitIdle(self.device)

    def close(self) -> None:
        """Wait for the queue to drain, then release the shared objects, the pool, the
        device, the messenger and the instance, in that order: waiting is not a release,
        and it must come before the first of them."""
        if not self._closed:
            self.wait_idle()
        super().close()
