<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40600">
	<ExternalLoads name="loads_leg">
		<objects>
			<ExternalForce name="right">
				<!--Name of the body the force is applied to.-->
				<applied_to_body>foot</applied_to_body>
				<!--Name of the body the force is expressed in (default is ground).-->
				<force_expressed_in_body>ground</force_expressed_in_body>
				<!--Name of the body the point is expressed in (default is ground).-->
				<point_expressed_in_body>ground</point_expressed_in_body>
				<!--Identifier (string) to locate the force to be applied in the data source.-->
				<force_identifier>ground_force_v</force_identifier>
				<!--Identifier (string) to locate the point to be applied in the data source.-->
				<point_identifier>ground_force_p</point_identifier>
				<!--Identifier (string) to locate the torque to be applied in the data source.-->
				<torque_identifier>ground_torque_</torque_identifier>
			</ExternalForce>
			<ExternalForce name="shin">
				<!--Name of the body the force is applied to.-->
				<applied_to_body>shank</applied_to_body>
				<!--Name of the body the force is expressed in (default is ground).-->
				<force_expressed_in_body>thigh</force_expressed_in_body>
				<!--Name of the body the point is expressed in (default is ground).-->
				<point_expressed_in_body>shank</point_expressed_in_body>
				<!--Identifier (string) to locate the force to be applied in the data source.-->
				<force_identifier>shin_force_</force_identifier>
				<!--Identifier (string) to locate the point to be applied in the data source.-->
				<point_identifier>shin_point_</point_identifier>
			</ExternalForce>
			<ExternalForce name="plate">
				<!--Name of the body the force is applied to.-->
				<applied_to_body>plate</applied_to_body>
				<!--Name of the body the force is expressed in (default is ground).-->
				<force_expressed_in_body>plate</force_expressed_in_body>
				<!--Name of the body the point is expressed in (default is ground).-->
				<point_expressed_in_body>foot</point_expressed_in_body>
				<!--Identifier (string) to locate the force to be applied in the data source.-->
				<force_identifier>plate_f</force_identifier>
				<!--Identifier (string) to locate the point to be applied in the data source.-->
				<point_identifier>plate_p</point_identifier>
				<!--Identifier (string) to locate the torque to be applied in the data source.-->
				<torque_identifier>plate_m</torque_identifier>
			</ExternalForce>
			<ExternalForce name="twist">
				<!--Name of the body the force is applied to.-->
				<applied_to_body>pelvis</applied_to_body>
				<!--Name of the body the force is expressed in (default is ground).-->
				<force_expressed_in_body>ground</force_expressed_in_body>
				<!--Name of the body the point is expressed in (default is ground).-->
				<point_expressed_in_body>ground</point_expressed_in_body>
				<!--Identifier (string) to locate the torque to be applied in the data source.-->
				<torque_identifier>twist_torque_</torque_identifier>
			</ExternalForce>
		</objects>
		<groups />
		<!--Storage file (.sto) containing (3) components of force and/or torque and point of application.Note: this file overrides the data source specified by the individual external forces if specified.-->
		<datafile>loads_leg.mot</datafile>
	</ExternalLoads>
</OpenSimDocument>
