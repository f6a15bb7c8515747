<?xml version="1.0" encoding="UTF-8"?>
<!-- shared-mime-info: a fit session folder's session.json (written by `pointdrape fit`
     and the GUI) opens in PointDrape. Installed to /usr/share/mime/packages; dpkg's trigger of
     shared-mime-info rebuilds the database. -->
<mime-info xmlns="http://www.freedesktop.org/standards/shared-mime-info">
  <mime-type type="application/x-pointdrape-session">
    <comment>PointDrape fit session</comment>
    <sub-class-of type="application/json"/>
    <generic-icon name="pointdrape"/>
    <glob pattern="session.json" weight="60"/>
    <!-- session.json is written with sorted keys: "format" comes after the body, cameras and
         file manifest, a few kB into the file. -->
    <magic priority="60">
      <match type="string" value="&quot;format&quot;: &quot;pointdrape-fit-session&quot;" offset="0:16384"/>
    </magic>
  </mime-type>
</mime-info>
