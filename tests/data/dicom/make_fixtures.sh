#!/bin/sh
# Regenerates the DICOM fixtures with pydicom (and DCMTK's dcmcjpeg/dcmcjpls for the JPEG
# copies), independent of volcast's reader. Needs Debian's python3-pydicom and dcmtk.
#
# Good series: 4 columns x 3 rows, PixelSpacing 0.5\0.25 (rows 0.5 mm apart, columns
# 0.25 mm: spacing (0.25, 0.5) in x, y), rows along +x, columns along +y, first slice at
# (-5.5, 7.25, z0), value(i, j, k) for column i, row j, slice k in order of position:
#   ct_int16/            5 slices 2.5 mm apart from z0 = 10, files named out of order;
#                        int16, explicit little endian, slope 1, intercept -1024,
#                        stored = 300 k + 10 j + i - 200, value = stored - 1024; also holds a
#                        README.txt and a DICOMDIR-like DICOM file without pixel data
#   rle/, deflated/, jpeg_lossless/, jpegls/   ct_int16 as RLE and deflated explicit little
#                        endian (pydicom's encoders), lossless JPEG (dcmcjpeg) and JPEG-LS
#                        (dcmcjpls): the same values
#   mr_uint16_reversed/  5 slices 3 mm apart from z0 = -20, file 1 the last slice; uint16,
#                        implicit little endian, no rescale tags, value = 40000 + 1000 k + 10 j + i
#   be_uint12_slope/     3 slices 1.5 mm apart from z0 = 0; explicit big endian, 16 bits
#                        allocated, 12 stored (HighBit 11) with the 4 bits above set to 1,
#                        unsigned, slope 0.5, intercept -10: value = 0.5 (100 k + 10 j + i + 1) - 10
#   be_int32/            2 slices 3 mm apart from z0 = 0; explicit big endian, int32, no rescale:
#                        value = 70000 k - 20000 j + i + 100
#   int12_signed/        3 slices 2 mm apart from z0 = 5; 16 bits allocated, 12 stored, signed,
#                        written without sign extension: value = 500 k + 10 j + i - 1000
#   uint8_odd/           3 x 3 pixels (odd length, padded), 2 slices 4 mm apart from z0 = 0;
#                        uint8, slope 2, intercept 1: value = 2 (50 k + 3 j + i) + 1
#   single_slice/        one slice of ct_int16 with SliceThickness 3 (the z spacing)
#   flipped/, coronal/, sagittal/   3 slices of ct_int16's values (file sK holds slice k),
#                        2.5 mm apart, in other axis-aligned orientations (rows along r,
#                        columns along c, slice K at p + 2.5 K n):
#                        flipped   r = -x, c = +y, p = (-5.5, 7.25, 10), n = +z
#                        coronal   r = +x, c = -z, p = (-5.5, 7.25, 10), n = +y
#                        sagittal  r = +y, c = -z, p = (-5.5, 7.25, 10), n = +x
# bad/*: one error each (tests/test_dicom.cpp lists what each must say).
# expected/*.txt: the voxels pydicom reads from Debian's CT5N series and MR_small.dcm
# (first line: dims; then the values, x fastest, slices in order of position).
set -e
cd "$(dirname "$0")"
rm -rf ct_int16 rle deflated jpeg_lossless jpegls mr_uint16_reversed be_uint12_slope be_int32 int12_signed uint8_odd single_slice flipped coronal sagittal bad expected
/usr/bin/python3 - <<'PY'
import os
import numpy as np
import pydicom
from pydicom.dataset import Dataset, FileDataset, FileMetaDataset
from pydicom.encaps import encapsulate
from pydicom.uid import (CTImageStorage, DeflatedExplicitVRLittleEndian, ExplicitVRBigEndian, ExplicitVRLittleEndian, ImplicitVRLittleEndian,
                         JPEG2000Lossless, RLELossless, generate_uid)

COLS, ROWS = 4, 3


def uid(*parts):
    return generate_uid(entropy_srcs=[str(p) for p in parts])  # deterministic


def slice_ds(series, k, z, pixels, *, syntax=ExplicitVRLittleEndian, signed=True, bits=16, stored=None,
             slope=1, intercept=-1024, x0=-5.5, y0=7.25, rows=ROWS, cols=COLS):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CTImageStorage
    meta.MediaStorageSOPInstanceUID = uid(series, k, z)
    meta.TransferSyntaxUID = syntax
    ds = FileDataset("", {}, file_meta=meta, preamble=b"\0" * 128)
    ds.is_little_endian = syntax != ExplicitVRBigEndian
    ds.is_implicit_VR = syntax == ImplicitVRLittleEndian
    ds.SOPClassUID = CTImageStorage
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = "CT"
    ds.StudyInstanceUID = uid("study")
    ds.SeriesInstanceUID = uid("series", series)
    ds.InstanceNumber = k + 1
    ds.ImagePositionPatient = [x0, y0, z]
    ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
    ds.PixelSpacing = [0.5, 0.25]
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.Rows, ds.Columns = rows, cols
    ds.BitsAllocated = bits
    ds.BitsStored = stored or bits
    ds.HighBit = ds.BitsStored - 1
    ds.PixelRepresentation = 1 if signed else 0
    if slope is not None:
        ds.RescaleSlope = slope
        ds.RescaleIntercept = intercept
    order = ">" if syntax == ExplicitVRBigEndian else "<"
    dtype = {8: "u1", 16: ("i2" if signed else "u2"), 32: ("i4" if signed else "u4")}[bits]
    data = np.asarray(pixels).astype(order + dtype).tobytes()
    ds.PixelData = data + (b"\0" if len(data) % 2 else b"")
    ds["PixelData"].VR = "OB" if bits == 8 else "OW"
    return ds


def ramp(k, a, b, c, d, rows=ROWS, cols=COLS):  # a k + b j + c i + d, as rows x columns
    j, i = np.mgrid[0:rows, 0:cols]
    return a * k + b * j + c * i + d


def save(ds, path):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    ds.save_as(path, write_like_original=False)


def ct(k, z=None, **kw):
    return slice_ds("ct", k, 10 + 2.5 * k if z is None else z, ramp(k, 300, 10, 1, -200), **kw)


# ct_int16: files named out of position order, plus files that are not DICOM images
for name, k in zip(["IM_0001", "IM_0002", "IM_0003", "IM_0004", "IM_0005"], [3, 0, 4, 1, 2]):
    save(ct(k), f"ct_int16/{name}")
with open("ct_int16/README.txt", "w") as f:
    f.write("Not DICOM: the reader skips this file.\n")
meta = FileMetaDataset()
meta.MediaStorageSOPClassUID = "1.2.840.10008.1.3.10"  # Media Storage Directory Storage
meta.MediaStorageSOPInstanceUID = uid("dicomdir")
meta.TransferSyntaxUID = ExplicitVRLittleEndian
d = FileDataset("", {}, file_meta=meta, preamble=b"\0" * 128)
d.is_little_endian, d.is_implicit_VR = True, False
d.FileSetID = "VOLCAST"
save(d, "ct_int16/DICOMDIR")

for k in range(5):
    ds = ct(k)
    ds.compress(RLELossless)
    save(ds, f"rle/slice{k}.dcm")
    ds = ct(k)
    ds.file_meta.TransferSyntaxUID = DeflatedExplicitVRLittleEndian  # the whole dataset zlib-deflated
    save(ds, f"deflated/slice{k}")

save(slice_ds("single", 0, 10, ramp(0, 300, 10, 1, -200)), "single_slice/only")
ds = pydicom.dcmread("single_slice/only")
ds.SliceThickness = 3
save(ds, "single_slice/only")

for n, k in enumerate([4, 3, 2, 1, 0]):
    save(slice_ds("mr", k, -20 + 3 * k, ramp(k, 1000, 10, 1, 40000), syntax=ImplicitVRLittleEndian, signed=False,
                  slope=None), f"mr_uint16_reversed/{n + 1:03d}")

for k in range(3):
    raw = ramp(k, 100, 10, 1, 1) | 0xF000  # junk above the 12 stored bits
    save(slice_ds("be", k, 1.5 * k, raw, syntax=ExplicitVRBigEndian, signed=False, stored=12, slope=0.5,
                  intercept=-10), f"be_uint12_slope/s{k}")

for k in range(2):
    save(slice_ds("be32", k, 3 * k, ramp(k, 70000, -20000, 1, 100), syntax=ExplicitVRBigEndian, bits=32, slope=None),
         f"be_int32/s{k}")

for k in range(3):
    raw = ramp(k, 500, 10, 1, -1000) & 0x0FFF  # 12-bit two's complement, not sign-extended
    save(slice_ds("s12", k, 5 + 2 * k, raw, signed=False, stored=12, slope=None), f"int12_signed/s{k}")
    ds = pydicom.dcmread(f"int12_signed/s{k}")
    ds.PixelRepresentation = 1
    save(ds, f"int12_signed/s{k}")

for k in range(2):
    save(slice_ds("u8", k, 4 * k, ramp(k, 50, 3, 1, 0, rows=3, cols=3), bits=8, signed=False, slope=2, intercept=1,
                  rows=3, cols=3), f"uint8_odd/s{k}")

# Axis-aligned orientations other than axial: (name, row and column cosines, slice step)
for name, orientation, step in [("flipped", [-1, 0, 0, 0, 1, 0], (0, 0, 2.5)),
                                ("coronal", [1, 0, 0, 0, 0, -1], (0, 2.5, 0)),
                                ("sagittal", [0, 1, 0, 0, 0, -1], (2.5, 0, 0))]:
    for k in range(3):
        ds = ct(k)
        ds.SeriesInstanceUID = uid("series", name)
        ds.ImageOrientationPatient = orientation
        ds.ImagePositionPatient = [-5.5 + k * step[0], 7.25 + k * step[1], 10 + k * step[2]]
        save(ds, f"{name}/s{k}")


# bad/NAME: three ct slices (2.5 mm apart from 10), edited by edit(k, ds) (None: not written)
def bad(name, edit, n=3):
    for k in range(n):
        ds = edit(k, ct(k))
        if ds is not None:
            save(ds, f"bad/{name}/s{k}")


def on(which, fn):  # edits slice `which` only
    def edit(k, ds):
        if k == which:
            fn(ds)
        return ds
    return edit


def set_(**tags):
    def fn(ds):
        for key, value in tags.items():
            setattr(ds, key, value)
    return fn


bad("mixed_series", lambda k, ds: (set_(SeriesInstanceUID=uid("other"))(ds) if k >= 3 else None) or ds, n=5)
bad("missing_slice", lambda k, ds: None if k == 2 else ds, n=5)
bad("duplicate_position", on(2, set_(ImagePositionPatient=[-5.5, 7.25, 12.5])))
bad("sheared", lambda k, ds: set_(ImagePositionPatient=[-5.5, 7.25 + 0.8 * k, 10 + 2.5 * k])(ds) or ds)
bad("oblique", lambda k, ds: set_(ImageOrientationPatient=[0.866025, 0.5, 0, -0.5, 0.866025, 0])(ds) or ds)
bad("rows_differ", lambda k, ds: ds if k != 1 else slice_ds("ct", 1, 12.5, ramp(1, 300, 10, 1, -200, rows=2), rows=2))
bad("spacing_differ", on(1, set_(PixelSpacing=[0.5, 0.3])))
bad("bits_differ", lambda k, ds: ds if k != 1 else slice_ds("ct", 1, 12.5, ramp(1, 1, 1, 1, 0), bits=8, signed=False))
bad("orientation_differ", on(1, set_(ImageOrientationPatient=[1, 0, 0, 0, 0.999, 0.0447])))
bad("no_position", on(1, lambda ds: delattr(ds, "ImagePositionPatient")))
bad("no_spacing", on(0, lambda ds: delattr(ds, "PixelSpacing")))
bad("no_orientation", on(2, lambda ds: delattr(ds, "ImageOrientationPatient")))
bad("spacing_one_value", lambda k, ds: set_(PixelSpacing=[0.5])(ds) or ds)
bad("spacing_zero", lambda k, ds: set_(PixelSpacing=[0.5, 0])(ds) or ds)
bad("slope_zero", on(1, set_(RescaleSlope=0)))
bad("rgb", lambda k, ds: set_(SamplesPerPixel=3, PhotometricInterpretation="RGB", PlanarConfiguration=0,
                               PixelData=bytes(3 * 2 * ROWS * COLS))(ds) or ds)
bad("bits12", lambda k, ds: set_(BitsAllocated=12, BitsStored=12, HighBit=11)(ds) or ds)
bad("columns_zero", lambda k, ds: set_(Columns=0, PixelData=b"")(ds) or ds)
bad("bits_stored", lambda k, ds: set_(BitsStored=17, HighBit=16)(ds) or ds)
bad("pixel_representation", lambda k, ds: set_(PixelRepresentation=2)(ds) or ds)
# (as LO: pydicom refuses to write a DS that is not a number)
bad("not_a_number", on(1, lambda ds: ds.__setitem__(0x00281052, pydicom.DataElement(0x00281052, "LO", "-1024x"))))
bad("high_bit", lambda k, ds: set_(BitsStored=12, HighBit=16)(ds) or ds)
bad("multiframe", lambda k, ds: set_(NumberOfFrames=2, PixelData=bytes(2 * 2 * ROWS * COLS))(ds) or ds)
bad("modality_lut", on(0, lambda ds: setattr(ds, "ModalityLUTSequence", [Dataset()])))
bad("short_pixel_data", on(1, lambda ds: setattr(ds, "PixelData", ds.PixelData[:20])))
bad("jpeg2000", lambda k, ds: (setattr(ds.file_meta, "TransferSyntaxUID", JPEG2000Lossless),
                               setattr(ds, "PixelData", encapsulate([b"\xff\x4f\xff\x51" + bytes(28)])),
                               ds)[-1])
bad("truncated", lambda k, ds: ds)
with open("bad/truncated/s1", "r+b") as f:  # the file ends 10 bytes into the 24 of the pixel data
    f.truncate(os.path.getsize("bad/truncated/s1") - 14)
bad("corrupt", lambda k, ds: ds)
with open("bad/corrupt/s2", "r+b") as f:  # a preamble, then a meta group whose length runs past the end
    f.seek(132)
    f.write(b"\x02\x00\x00\x00UL\x04\x00\xff\xff\xff\x7f" + bytes(16))
    f.truncate(160)
os.makedirs("bad/not_dicom", exist_ok=True)
with open("bad/not_dicom/README.txt", "w") as f:
    f.write("No DICOM here.\n")
with open("bad/not_dicom/volume.raw", "wb") as f:
    f.write(bytes(range(200)))

# What pydicom reads from the real data: CT5N (HU, sorted by z) and MR_small
os.makedirs("expected", exist_ok=True)
data = os.path.dirname(pydicom.__file__) + "/data/test_files/"
ct5n = data + "dicomdirtests/98892001/CT5N/"
slices = sorted((pydicom.dcmread(ct5n + f) for f in os.listdir(ct5n)), key=lambda d: float(d.ImagePositionPatient[2]))
hu = [d.pixel_array * float(d.RescaleSlope) + float(d.RescaleIntercept) for d in slices]
mr = pydicom.dcmread(data + "MR_small.dcm").pixel_array
for name, arrays in [("ct5n", hu), ("mr_small", [mr])]:
    with open(f"expected/{name}.txt", "w") as f:
        rows, cols = arrays[0].shape
        f.write(f"{cols} {rows} {len(arrays)}\n")
        for a in arrays:
            for r in a:
                f.write(" ".join(str(int(v)) for v in r) + "\n")
PY

# The JPEG copies of ct_int16, by DCMTK's encoders (lossless: the same values)
mkdir -p jpeg_lossless jpegls
for f in ct_int16/IM_*; do
  dcmcjpeg --encode-lossless-sv1 "$f" "jpeg_lossless/$(basename "$f")"
  dcmcjpls --encode-lossless "$f" "jpegls/$(basename "$f")"
done
