/*
 * The tracker's USB descriptors: a full-speed HID device with one interrupt IN
 * endpoint polled every millisecond (the 1 kHz report rate) and feature reports over
 * the control endpoint. The MCU's USB stack and the USB/IP server of the VM tests
 * (hil/usbip) serve these same bytes. Freestanding C11, constant data.
 */
#ifndef ARKIOSK_FIRMWARE_USB_DESCRIPTORS_H
#define ARKIOSK_FIRMWARE_USB_DESCRIPTORS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Standard descriptor types and the HID class's (USB 2.0 table 9-5; HID 1.11 7.1). */
#define AKT_USB_DT_DEVICE 0x01u
#define AKT_USB_DT_CONFIG 0x02u
#define AKT_USB_DT_STRING 0x03u
#define AKT_USB_DT_INTERFACE 0x04u
#define AKT_USB_DT_ENDPOINT 0x05u
#define AKT_USB_DT_HID 0x21u
#define AKT_USB_DT_HID_REPORT 0x22u

#define AKT_USB_EP0_SIZE 64u
#define AKT_USB_IN_ENDPOINT 0x81u   /* interrupt IN, endpoint 1 */
#define AKT_USB_IN_PACKET_SIZE 64u  /* one pose report (62 bytes) per packet */
#define AKT_USB_IN_INTERVAL_MS 1u   /* full speed: bInterval in frames of 1 ms */
#define AKT_USB_CONFIG_VALUE 1u
#define AKT_USB_MAX_POWER_MA 100u

/* String indexes (0 is the language list). */
#define AKT_USB_STRING_MANUFACTURER 1u
#define AKT_USB_STRING_PRODUCT 2u
#define AKT_USB_STRING_SERIAL 3u
#define AKT_USB_MANUFACTURER "arkiosk"
#define AKT_USB_PRODUCT "arkiosk 6D tracker"

/* The device descriptor (18 bytes). bcdDevice is the firmware version. */
const uint8_t* akt_usb_device_descriptor(size_t* length);
/* The configuration descriptor with its interface, HID and endpoint descriptors
 * (wTotalLength bytes). */
const uint8_t* akt_usb_config_descriptor(size_t* length);
/* String descriptor INDEX as UTF-16LE into out (serial: the device's serial number,
 * for AKT_USB_STRING_SERIAL). Returns its length, or 0 for an unknown index or when
 * capacity is too small. */
size_t akt_usb_string_descriptor(uint8_t index, const char* serial, uint8_t* out,
                                 size_t capacity);

#ifdef __cplusplus
}
#endif

#endif /* ARKIOSK_FIRMWARE_USB_DESCRIPTORS_H */
