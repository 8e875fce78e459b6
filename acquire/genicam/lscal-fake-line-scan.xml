<?xml version="1.0" encoding="utf-8"?>
<!--
  lscal's GenICam description of Aravis's fake GigE Vision camera as a line-scan camera with a
  capture trigger and an encoder input. lscal's simulated GigE camera
  (acquire/src/aravis/simulated_gige_camera.cc) serves it by default; installed as
  share/lscal/genicam/lscal-fake-line-scan.xml (docs/acquire.md, "Simulated GigE Vision camera").

  Where it comes from: written for lscal, in the GenApi schema's format, against the register map
  of Aravis 0.8.26's fake camera (src/arvfakecamera.h and arvfakecamera.c: the register addresses,
  and which of them the fake acts on). The fake serves whatever file it is given
  (arv_gv_fake_camera_new_full, arv-fake-gv-camera-0.8 -g FILE); its behaviour is in its C code,
  which reads Width 0x100, Height 0x104, PixelFormat 0x128, acquisition 0x124, the frame period
  0x138 (microseconds) and one trigger engine: TriggerMode 0x300 (0 free running, 1 triggered,
  any other value neither), TriggerSource 0x304 (1 = Software), TriggerSoftware 0x30c. Any other
  address below 0x10000 is plain memory that keeps what is written.

  What differs from Aravis's own file (src/arv-fake-camera.xml), and why:
  * TriggerSelector offers FrameStart (0) and LineStart (2), kept in a register of its own, 0x310
    (plain memory), so that the device side can read which one is selected.
  * Each trigger has its own settings, as on a real line-scan camera:
      TriggerMode      FrameStart: bit 31 (value 1) of 0x300; LineStart: bit 30 (value 2) of 0x300
      TriggerSource    0x304 + 0x20 x selector (FrameStart 0x304, LineStart 0x344)
      TriggerActivation 0x308 + 0x20 x selector (0x308, 0x348)
      TriggerDivider   0x314 + 0x20 x selector (0x314, 0x354; a trigger every N rising edges)
    FrameStart's mode and source are the fake's own engine, which then behaves as a camera would:
    both modes Off (0) free running; FrameStart On (1) triggered; LineStart On (2) neither: no
    frame unless lscal's simulated camera sends one. The fake itself only ever sends a whole frame
    of Height lines per trigger; LineStart (one line per TriggerDivider rising edges of its
    source, a frame once Height lines are in) and the electrical inputs are lscal's simulated
    camera, which reads these registers and fires frames through the fake's software trigger.
  * TriggerSource offers Line0 (0), Software (1), Line1 (2) and Line2 (3). The fake has no
    electrical input: the simulated camera's in-memory lines stand in for Line0 (its
    trigger_line: the rig's trigger output) and Line1 (its encoder_line: the conveyor's encoder);
    Line2 has nothing wired.
  * PixelFormat offers Mono8, Mono12, Mono12Packed and Mono16 (the fake's PayloadSize uses the
    format's bits per pixel: 12-bit packed is 3 bytes per 2 pixels).
  * No AcquisitionStart trigger, no binning, offsets, gain modes or debug registers: lscal's
    backend uses none of them.
  The registers the host writes keep their values until the fake is powered again (the simulated
  camera's replug); at power-up the simulated camera sets both dividers to 1.
-->
<RegisterDescription
    ModelName="FakeLineScan"
    VendorName="lscal"
    StandardNameSpace="None"
    SchemaMajorVersion="1"
    SchemaMinorVersion="0"
    SchemaSubMinorVersion="1"
    MajorVersion="1"
    MinorVersion="0"
    SubMinorVersion="0"
    ToolTip="Aravis's fake camera described as a line-scan camera with an encoder input"
    ProductGuid="6c736361-6c00-0000-0000-000000000001"
    VersionGuid="6c736361-6c00-0000-0000-000000000001"
    xmlns="http://www.genicam.org/GenApi/Version_1_0"
    xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:schemaLocation="http://www.genicam.org/GenApi/Version_1_0 GenApiSchema.xsd">

  <Category Name="Root" NameSpace="Standard">
    <pFeature>DeviceControl</pFeature>
    <pFeature>ImageFormatControl</pFeature>
    <pFeature>AcquisitionControl</pFeature>
    <pFeature>AnalogControl</pFeature>
    <pFeature>TransportLayerControl</pFeature>
  </Category>

  <!-- Device control: the GigE Vision bootstrap strings the fake fills in. -->
  <Category Name="DeviceControl" NameSpace="Standard">
    <pFeature>DeviceVendorName</pFeature>
    <pFeature>DeviceModelName</pFeature>
    <pFeature>DeviceVersion</pFeature>
    <pFeature>DeviceID</pFeature>
  </Category>
  <StringReg Name="DeviceVendorName" NameSpace="Standard">
    <Address>0x48</Address><Length>32</Length><AccessMode>RO</AccessMode><pPort>Device</pPort>
  </StringReg>
  <StringReg Name="DeviceModelName" NameSpace="Standard">
    <Address>0x68</Address><Length>32</Length><AccessMode>RO</AccessMode><pPort>Device</pPort>
  </StringReg>
  <StringReg Name="DeviceVersion" NameSpace="Standard">
    <Address>0x88</Address><Length>32</Length><AccessMode>RO</AccessMode><pPort>Device</pPort>
  </StringReg>
  <StringReg Name="DeviceID" NameSpace="Standard">
    <Address>0xd8</Address><Length>16</Length><AccessMode>RO</AccessMode><pPort>Device</pPort>
  </StringReg>

  <!-- Image format: Width pixels per line, Height lines per buffer. -->
  <Category Name="ImageFormatControl" NameSpace="Standard">
    <pFeature>SensorWidth</pFeature>
    <pFeature>Width</pFeature>
    <pFeature>Height</pFeature>
    <pFeature>PixelFormat</pFeature>
  </Category>
  <Integer Name="SensorWidth" NameSpace="Standard">
    <pValue>LscalSensorWidthReg</pValue>
  </Integer>
  <IntReg Name="LscalSensorWidthReg" NameSpace="Custom">
    <Address>0x11c</Address><Length>4</Length><AccessMode>RO</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <Integer Name="Width" NameSpace="Standard">
    <pValue>LscalWidthReg</pValue>
    <Min>1</Min>
    <pMax>SensorWidth</pMax>
    <Inc>1</Inc>
  </Integer>
  <IntReg Name="LscalWidthReg" NameSpace="Custom">
    <Address>0x100</Address><Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <Integer Name="Height" NameSpace="Standard">
    <ToolTip>Lines per buffer</ToolTip>
    <pValue>LscalHeightReg</pValue>
    <Min>1</Min>
    <Max>2048</Max>
    <Inc>1</Inc>
  </Integer>
  <IntReg Name="LscalHeightReg" NameSpace="Custom">
    <Address>0x104</Address><Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <!-- Values: the GigE Vision pixel format codes (bits per pixel in bits 16..23). -->
  <Enumeration Name="PixelFormat" NameSpace="Standard">
    <EnumEntry Name="Mono8" NameSpace="Standard"><Value>0x01080001</Value></EnumEntry>
    <EnumEntry Name="Mono12" NameSpace="Standard"><Value>0x01100005</Value></EnumEntry>
    <EnumEntry Name="Mono12Packed" NameSpace="Standard"><Value>0x010c0006</Value></EnumEntry>
    <EnumEntry Name="Mono16" NameSpace="Standard"><Value>0x01100007</Value></EnumEntry>
    <pValue>LscalPixelFormatReg</pValue>
  </Enumeration>
  <IntReg Name="LscalPixelFormatReg" NameSpace="Custom">
    <Address>0x128</Address><Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>

  <!-- Acquisition and triggers. -->
  <Category Name="AcquisitionControl" NameSpace="Standard">
    <pFeature>AcquisitionMode</pFeature>
    <pFeature>AcquisitionStart</pFeature>
    <pFeature>AcquisitionStop</pFeature>
    <pFeature>AcquisitionFrameRate</pFeature>
    <pFeature>TriggerSelector</pFeature>
    <pFeature>TriggerMode</pFeature>
    <pFeature>TriggerSource</pFeature>
    <pFeature>TriggerActivation</pFeature>
    <pFeature>TriggerDivider</pFeature>
    <pFeature>TriggerSoftware</pFeature>
    <pFeature>ExposureTimeAbs</pFeature>
  </Category>
  <Enumeration Name="AcquisitionMode" NameSpace="Standard">
    <EnumEntry Name="Continuous" NameSpace="Standard"><Value>1</Value></EnumEntry>
    <pValue>LscalAcquisitionModeReg</pValue>
  </Enumeration>
  <IntReg Name="LscalAcquisitionModeReg" NameSpace="Custom">
    <Address>0x12c</Address><Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <Command Name="AcquisitionStart" NameSpace="Standard">
    <pValue>LscalAcquisitionReg</pValue>
    <CommandValue>1</CommandValue>
  </Command>
  <Command Name="AcquisitionStop" NameSpace="Standard">
    <pValue>LscalAcquisitionReg</pValue>
    <CommandValue>0</CommandValue>
  </Command>
  <IntReg Name="LscalAcquisitionReg" NameSpace="Custom">
    <Address>0x124</Address><Length>4</Length><AccessMode>WO</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <!-- Frames per second, kept by the fake as a period in microseconds (free running only). -->
  <Float Name="AcquisitionFrameRate" NameSpace="Standard">
    <pValue>LscalFrameRateFromPeriod</pValue>
    <Min>0.1</Min>
    <Max>1000</Max>
  </Float>
  <Converter Name="LscalFrameRateFromPeriod" NameSpace="Custom">
    <FormulaTo>(1000000 / FROM)</FormulaTo>
    <FormulaFrom>(1000000 / TO)</FormulaFrom>
    <pValue>LscalFramePeriodReg</pValue>
  </Converter>
  <IntReg Name="LscalFramePeriodReg" NameSpace="Custom">
    <Address>0x138</Address><Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <!-- What a trigger starts: a frame of Height lines, or one line (an encoder edge). -->
  <Enumeration Name="TriggerSelector" NameSpace="Standard">
    <pSelected>TriggerMode</pSelected>
    <pSelected>TriggerSource</pSelected>
    <pSelected>TriggerActivation</pSelected>
    <pSelected>TriggerDivider</pSelected>
    <EnumEntry Name="FrameStart" NameSpace="Standard"><Value>0</Value></EnumEntry>
    <EnumEntry Name="LineStart" NameSpace="Standard"><Value>2</Value></EnumEntry>
    <pValue>LscalTriggerSelectorReg</pValue>
  </Enumeration>
  <IntReg Name="LscalTriggerSelectorReg" NameSpace="Custom">
    <Address>0x310</Address><Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <!-- Both modes in the fake's TriggerMode register, one bit each (its engine: 0 free running,
       1 FrameStart triggered, 2 LineStart: neither). -->
  <Enumeration Name="TriggerMode" NameSpace="Standard">
    <EnumEntry Name="Off" NameSpace="Standard"><Value>0</Value></EnumEntry>
    <EnumEntry Name="On" NameSpace="Standard"><Value>1</Value></EnumEntry>
    <pValue>LscalTriggerMode</pValue>
  </Enumeration>
  <Integer Name="LscalTriggerMode" NameSpace="Custom">
    <pIndex>LscalTriggerSelectorReg</pIndex>
    <pValueIndexed Index="2">LscalLineStartModeBit</pValueIndexed>
    <pValueDefault>LscalFrameStartModeBit</pValueDefault>
  </Integer>
  <MaskedIntReg Name="LscalFrameStartModeBit" NameSpace="Custom">
    <Address>0x300</Address><Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Bit>31</Bit><Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </MaskedIntReg>
  <MaskedIntReg Name="LscalLineStartModeBit" NameSpace="Custom">
    <Address>0x300</Address><Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Bit>30</Bit><Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </MaskedIntReg>
  <Enumeration Name="TriggerSource" NameSpace="Standard">
    <EnumEntry Name="Line0" NameSpace="Standard"><Value>0</Value></EnumEntry>
    <EnumEntry Name="Software" NameSpace="Standard"><Value>1</Value></EnumEntry>
    <EnumEntry Name="Line1" NameSpace="Standard"><Value>2</Value></EnumEntry>
    <EnumEntry Name="Line2" NameSpace="Standard"><Value>3</Value></EnumEntry>
    <pValue>LscalTriggerSourceReg</pValue>
  </Enumeration>
  <IntReg Name="LscalTriggerSourceReg" NameSpace="Custom">
    <Address>0x304</Address><pIndex Offset="0x20">LscalTriggerSelectorReg</pIndex>
    <Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <Enumeration Name="TriggerActivation" NameSpace="Standard">
    <EnumEntry Name="RisingEdge" NameSpace="Standard"><Value>0</Value></EnumEntry>
    <pValue>LscalTriggerActivationReg</pValue>
  </Enumeration>
  <IntReg Name="LscalTriggerActivationReg" NameSpace="Custom">
    <Address>0x308</Address><pIndex Offset="0x20">LscalTriggerSelectorReg</pIndex>
    <Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <!-- SFNC TriggerDivider: the selected trigger fires on the first rising edge, then every N-th. -->
  <Integer Name="TriggerDivider" NameSpace="Standard">
    <ToolTip>Rising edges of the trigger source per trigger</ToolTip>
    <pValue>LscalTriggerDividerReg</pValue>
    <Min>1</Min>
    <Max>65535</Max>
    <Inc>1</Inc>
  </Integer>
  <IntReg Name="LscalTriggerDividerReg" NameSpace="Custom">
    <Address>0x314</Address><pIndex Offset="0x20">LscalTriggerSelectorReg</pIndex>
    <Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <Command Name="TriggerSoftware" NameSpace="Standard">
    <pValue>LscalTriggerSoftwareReg</pValue>
    <CommandValue>1</CommandValue>
  </Command>
  <IntReg Name="LscalTriggerSoftwareReg" NameSpace="Custom">
    <Address>0x30c</Address><Length>4</Length><AccessMode>WO</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>
  <!-- Exposure in microseconds; the fake passes it to its fill pattern. -->
  <Float Name="ExposureTimeAbs" NameSpace="Standard">
    <pValue>LscalExposureUs</pValue>
    <Min>1</Min>
    <Max>1000000</Max>
  </Float>
  <Converter Name="LscalExposureUs" NameSpace="Custom">
    <FormulaTo>FROM</FormulaTo>
    <FormulaFrom>TO</FormulaFrom>
    <pValue>LscalExposureReg</pValue>
  </Converter>
  <IntReg Name="LscalExposureReg" NameSpace="Custom">
    <Address>0x120</Address><Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>

  <Category Name="AnalogControl" NameSpace="Standard">
    <pFeature>GainRaw</pFeature>
  </Category>
  <Integer Name="GainRaw" NameSpace="Standard">
    <pValue>LscalGainReg</pValue>
    <Min>0</Min>
    <Max>10</Max>
  </Integer>
  <IntReg Name="LscalGainReg" NameSpace="Custom">
    <Address>0x110</Address><Length>4</Length><AccessMode>RW</AccessMode><pPort>Device</pPort>
    <Sign>Unsigned</Sign><Endianess>BigEndian</Endianess>
  </IntReg>

  <!-- Bytes per buffer, as the fake computes it: Width x Height x bits per pixel / 8. -->
  <Category Name="TransportLayerControl" NameSpace="Standard">
    <pFeature>PayloadSize</pFeature>
  </Category>
  <IntSwissKnife Name="PayloadSize" NameSpace="Standard">
    <pVariable Name="W">Width</pVariable>
    <pVariable Name="H">Height</pVariable>
    <pVariable Name="PF">LscalPixelFormatReg</pVariable>
    <Formula>W * H * ((PF &gt;&gt; 16) &amp; 0xFF) / 8</Formula>
  </IntSwissKnife>

  <Port Name="Device" NameSpace="Standard"/>
</RegisterDescription>
