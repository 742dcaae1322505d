<?xml version="1.0"?>
<settings><define name="MASS" value="1"/></settings>
